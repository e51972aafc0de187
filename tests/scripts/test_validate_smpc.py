"""``scripts/validate_smpc.py``: the linear guarantee check's command line."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

import validate_smpc as validate
from campaigns.metrics import DEVIATION_BOUNDS

pytestmark = pytest.mark.integration  # starts subprocesses

SCRIPT = Path(validate.__file__)


def test_cli_json_on_small_runs(small_design, monkeypatch, capsys):
    import smpc_autopilot.design

    monkeypatch.setattr(smpc_autopilot.design, "design_smpc", lambda *a, **k: small_design)
    assert validate.main(["--runs", "10", "--steps", "3", "--json", "--workers", "1"]) == 0
    out = capsys.readouterr()
    result = json.loads(out.out)
    for premise in ("iid", "fixed"):
        assert 0.0 <= result[premise]["infeasible_share"] <= 1.0
        for name in DEVIATION_BOUNDS:
            entry = result[premise]["states"][name]
            assert 0.0 <= entry["violation_share"] <= entry["upper_bound"] <= 1.0
    assert result["settings"]["runs"] == 10 and "design" in result
    assert validate.main(["--runs", "5", "--steps", "2", "--workers", "1"]) == 0
    text = capsys.readouterr().out
    assert "iid: q drawn i.i.d. at every step" in text and "hard QP not solved" in text


@pytest.mark.parametrize("argv,needle", [
    (["--runs", "0"], "runs"), (["--runs", "many"], "--runs"), (["--steps", "-2"], "steps"),
    (["--confidence", "1"], "confidence"), (["--confidence", "0"], "confidence"),
    (["--start-fraction", "1.5"], "start-fraction"), (["--workers", "-1"], "--workers"),
    (["--backend", "osqp"], "--backend"), (["--seed", "-3"], "seed"),
])
def test_cli_bad_input_exits_2_with_one_line(argv, needle, capsys):
    assert validate.main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("validate_smpc.py: error:"), err
    assert needle in err


@pytest.mark.slow
def test_script_entry_point_no_traceback():
    proc = subprocess.run([sys.executable, str(SCRIPT), "--runs", "-1"],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert proc.stderr.count("\n") == 1
