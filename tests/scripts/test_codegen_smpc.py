"""``scripts/codegen_smpc.py``: the C generator's command line."""

import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = [pytest.mark.integration, pytest.mark.slow]  # subprocesses; slow

SCRIPT = Path(__file__).resolve().parents[2] / "scripts" / "codegen_smpc.py"


def test_codegen_cli_bad_input_exits_2_with_one_line(tmp_path):
    for args, word in ((("--max-iterations", "0"), "max_iterations"),
                       (("--settings", str(tmp_path / "none.toml")), "none.toml")):
        r = subprocess.run([sys.executable, str(SCRIPT), *args, "--out", str(tmp_path / "c")],
                           capture_output=True, text=True, cwd=tmp_path,
                           timeout=120)
        assert r.returncode == 2 and word in r.stderr, r.stderr
        assert len(r.stderr.strip().splitlines()) == 1 and "Traceback" not in r.stderr
        assert not (tmp_path / "c").exists()
