"""``scripts/guidance_table.py``: the guidance comparison's markdown table."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = [pytest.mark.integration, pytest.mark.slow]  # subprocesses; slow

REPO = Path(__file__).resolve().parents[2]


def test_guidance_table_script(guidance_comparison, tmp_path):
    _, out, _ = guidance_comparison
    script = REPO / "scripts" / "guidance_table.py"
    done = subprocess.run([sys.executable, str(script), str(out), str(out)], capture_output=True,
                          text=True, env=dict(os.environ, PYTHONPATH=str(REPO)), timeout=120)
    assert done.returncode == 0, done.stderr
    rows = json.loads((out / "guidance.json").read_text())
    lines = done.stdout.splitlines()
    assert sum(line.startswith("| corner |") for line in lines) == 2 * len(rows)
    assert any(line.startswith("| CTE RMS on straights [m] |") for line in lines)
    bad = subprocess.run([sys.executable, str(script), str(tmp_path)], capture_output=True,
                         text=True, env=dict(os.environ, PYTHONPATH=str(REPO)), timeout=120)
    assert bad.returncode == 2 and len(bad.stderr.strip().splitlines()) == 1
    assert "guidance.json" in bad.stderr
