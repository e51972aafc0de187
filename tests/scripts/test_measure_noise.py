"""``scripts/measure_noise.py``: the one-step residual statistics from the command line."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

from aircraft.linear_models import LATERAL_STATES, LONGITUDINAL_STATES
from tests.aircraft.test_residuals import STATISTICS

pytestmark = [pytest.mark.integration, pytest.mark.slow]  # subprocesses; slow

REPO = Path(__file__).resolve().parents[2]


def run(*args):
    return subprocess.run([sys.executable, str(REPO / "scripts" / "measure_noise.py"), *args],
                          capture_output=True, text=True, timeout=120)


def test_cli_json_and_table():
    out = run("--duration-s", "5", "--seed", "2", "--mass-scale", "1.1", "--json")
    assert out.returncode == 0, out.stderr
    record = json.loads(out.stdout)
    assert record["settings"]["mass_scale"] == 1.1 and record["samples"] == 50
    assert set(record["longitudinal"]["u"]) == STATISTICS
    out = run("--duration-s", "5", "--turbulence-w20-mps", "0", "--wind-mps", "0")
    assert out.returncode == 0, out.stderr
    rows = [line.split() for line in out.stdout.splitlines()]
    assert [r[1] for r in rows[2:]] == [*LONGITUDINAL_STATES, *LATERAL_STATES]
    assert rows[1][-2:] == ["p99/TII", "p99-obs"] and rows[0][0] == "ideal"
    out = run("--duration-s", "5", "--sensing", "estimated", "--json")
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout)["sensing"] == "estimated"


@pytest.mark.parametrize("args, words", [
    (["--duration-s", "0"], "--duration-s"),
    (["--seed", "x"], "--seed"),
    (["--mass-scale", "5"], "--mass-scale"),
    (["--bogus"], "unrecognized arguments: --bogus"),
    (["--speed-scale", "2.9"], "no wings-level trim"),
])
def test_cli_bad_input_exits_2_with_one_line(args, words):
    out = run(*args)
    assert out.returncode == 2
    assert out.stdout == ""
    assert len(out.stderr.strip().splitlines()) == 1 and words in out.stderr
    assert "Traceback" not in out.stderr
