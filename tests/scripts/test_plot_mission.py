"""``scripts/plot_mission.py``: a figure per mission, one-line errors."""

import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.integration  # starts subprocesses

ROOT = Path(__file__).resolve().parents[2]
NAMES = ("landslide", "paddy", "urban")


@pytest.mark.slow
def test_summary_is_printed_and_a_figure_written_per_mission(tmp_path):
    """The user's script: one figure per mission, one line of figures per flight."""
    for name in NAMES:
        out = tmp_path / f"{name}.png"
        result = subprocess.run([sys.executable, str(ROOT / "scripts" / "plot_mission.py"), name,
                                 "--out", str(out)], capture_output=True, text=True, timeout=120)
        assert result.returncode == 0, result.stderr
        assert out.stat().st_size > 20_000 and out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        lines = [line for line in result.stdout.splitlines() if line.startswith(name)]
        assert len(lines) == 2 and "crosswind 1 m/s" in lines[1]


def test_script_exit_2_with_one_line_for_a_malformed_mission(tmp_path):
    bad = tmp_path / "bad.plan"
    bad.write_text('{"fileType": "Plan", "mission": {"items": []}}')
    result = subprocess.run([sys.executable, str(ROOT / "scripts" / "plot_mission.py"), str(bad)],
                            capture_output=True, text=True, timeout=60)
    assert result.returncode == 2
    assert result.stdout == ""
    assert len(result.stderr.splitlines()) == 1 and str(bad) in result.stderr
    missing = subprocess.run([sys.executable, str(ROOT / "scripts" / "plot_mission.py"),
                              str(tmp_path / "none.plan")], capture_output=True, text=True,
                             timeout=60)
    assert missing.returncode == 2 and len(missing.stderr.splitlines()) == 1


def test_write_missions_writes_the_shipped_files(tmp_path):
    """``scripts/write_missions.py`` writes the three missions as shipped in campaigns/."""
    script = ROOT / "scripts" / "write_missions.py"
    result = subprocess.run([sys.executable, str(script), "--out", str(tmp_path)],
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    for name in NAMES:
        assert (tmp_path / f"{name}.plan").read_text() == (
            ROOT / "campaigns" / f"{name}.plan").read_text()
    bad = subprocess.run([sys.executable, str(script), "--out", str(tmp_path / "none")],
                         capture_output=True, text=True, timeout=60)
    assert bad.returncode == 2 and len(bad.stderr.splitlines()) == 1
    assert "not a folder" in bad.stderr
