"""``scripts/guarantee_table.py``: the guarantee check's markdown table."""

import subprocess
import sys
from pathlib import Path

import pytest

from tests.campaigns.test_guarantee import ROWS, campaign, upper  # noqa: F401 - campaign: fixture

pytestmark = [pytest.mark.integration, pytest.mark.slow]  # subprocesses; slow


def test_markdown_table_script(campaign, tmp_path):
    script = Path(__file__).resolve().parents[2] / "scripts" / "guarantee_table.py"
    proc = subprocess.run([sys.executable, str(script), str(campaign)], capture_output=True,
                          text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    row = next(line for line in proc.stdout.splitlines() if line.startswith("| dp_radps"))
    bound = 100 * upper(90, 3 * ROWS, 0.99)  # 30 of 400 samples in each of 3 runs
    assert row == f"| dp_radps (±0.1) | 7.500 / {bound:.3f} / 3 of 3 / exceeded |"
    assert "| synthetic | dp_radps | 7.500 | 30.000 | 0.000 |" in proc.stdout
    bad = subprocess.run([sys.executable, str(script), str(tmp_path / "none")],
                         capture_output=True, text=True, timeout=60)
    assert bad.returncode == 2 and bad.stderr.count("\n") == 1 and "Traceback" not in bad.stderr
