"""scripts/campaign_table.py: one markdown row per campaign folder, one-line errors."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.integration  # starts subprocesses

REPO = Path(__file__).resolve().parents[2]
SCRIPT = REPO / "scripts" / "campaign_table.py"
STATES = ("du_mps", "dalpha_rad", "dtheta_rad", "dq_radps", "dh_m", "dv_mps", "dp_radps",
          "dr_radps", "dphi_rad")


def _summary(folder: Path) -> None:
    stats = {"mean": 1.0, "median": 1.0, "min": 0.5, "max": 1.5}
    viol = {k: 0.0 for k in STATES}
    worst = dict(viol, dp_radps=0.07)
    run = {"index": 3, "status": "completed", "violation_fraction": worst}
    agg = {"runs": 2, "completed": 2, "violation_fraction": viol, "violation_fraction_max": worst,
           "loop_step_shares": {"longitudinal": {"hard": 0.99, "soft": 0.01, "feedback": 0.0},
                                "lateral": {"hard": 1.0, "soft": 0.0, "feedback": 0.0}},
           "governed_share": {"longitudinal": 0.0, "lateral": 0.05},
           "reference_violation_fraction": {"u": 0.0, "h": 0.0, "phi": 0.04},
           "reference_violation_fraction_max": {"u": 0.0, "h": 0.0, "phi": 0.09}}
    for name in ("altitude_error_rms_m", "cte_rms_m", "extra_heading_turns", "battery_used_pct",
                 "sim_time_s", "step_median_ms", "step_p99_ms", "real_time_factor"):
        agg[name] = stats
    folder.mkdir()
    (folder / "summary.json").write_text(json.dumps(
        {"scenario": "paddy", "runs": [run, dict(run, index=4)], "aggregate": agg}))


def _run(*args):
    return subprocess.run([sys.executable, str(SCRIPT), *map(str, args)], capture_output=True,
                          text=True, timeout=60)


def test_one_row_per_campaign_with_the_worst_state(tmp_path):
    _summary(tmp_path / "a")
    out = _run(tmp_path / "a")
    assert out.returncode == 0, out.stderr
    lines = out.stdout.strip().splitlines()
    assert len(lines) == 3 and lines[2].startswith("| paddy | 2/2 | 99.0 / 1.0 / 0.0 |")
    assert "dp_radps 0.0 / 7.0" in lines[2] and "4.0 (9.0)" in lines[2]
    rows = json.loads(_run(tmp_path / "a", "--json").stdout)
    assert rows[0]["worst_run_by_h"] == 3 and rows[0]["step_p99_ms"] == 1.0


def test_bad_folder_is_one_line_and_exit_2(tmp_path):
    out = _run(tmp_path / "missing")
    assert out.returncode == 2 and len(out.stderr.strip().splitlines()) == 1
    assert "no campaign summary" in out.stderr and "Traceback" not in out.stderr
    (tmp_path / "bad").mkdir()
    (tmp_path / "bad" / "summary.json").write_text("{not json")
    out = _run(tmp_path / "bad")
    assert out.returncode == 2 and "not JSON" in out.stderr
