"""scripts/trim.py and scripts/linearize.py as a user runs them (and benchmark.py's options)."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = [pytest.mark.integration, pytest.mark.slow]  # subprocesses; slow

REPO = Path(__file__).resolve().parents[2]


def run(script, *args):
    return subprocess.run([sys.executable, str(REPO / "scripts" / script), *args],
                          capture_output=True, text=True, timeout=120)


def test_trim_json():
    out = run("trim.py", "--airspeed", "13.5", "--altitude", "100", "--json")
    assert out.returncode == 0, out.stderr
    data = json.loads(out.stdout)
    for key in ("alpha_deg", "theta_deg", "elevator", "throttle", "motor_power_fraction",
                "electric_power_w", "endurance_min"):
        assert key in data
    assert data["alpha_deg"] == pytest.approx(5.18, abs=0.3)


def test_trim_scaled():
    out = run("trim.py", "--mass-scale", "1.3", "--inertia-scale", "0.7", "--json")
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout)["alpha_deg"] > 6.0


def test_linearize_json():
    out = run("linearize.py", "--json", "--mass-scale", "1.1", "--speed-scale", "0.9",
              "--inertia-scale", "1.2")
    assert out.returncode == 0, out.stderr
    data = json.loads(out.stdout)
    lon, lat = data["longitudinal"], data["lateral"]
    assert lon["states"] == ["u", "alpha", "theta", "q", "h"]
    assert lon["inputs"] == ["throttle", "elevator"] and lon["dt_s"] == 0.1
    assert len(lon["A"]) == 5 and len(lon["B"][0]) == 2
    assert lat["states"] == ["v", "p", "r", "phi"] and len(lat["B"]) == 4


@pytest.mark.parametrize("script, args, words", [
    ("trim.py", ["--airspeed", "-3"], "--airspeed"),
    ("trim.py", ["--mass-scale", "0"], "--mass-scale"),
    ("trim.py", ["--bogus"], "unrecognized arguments: --bogus"),
    ("trim.py", ["--airspeed", "40"], "no wings-level trim"),
    ("linearize.py", ["--speed-scale", "0"], "--speed-scale"),
    ("linearize.py", ["--inertia-scale", "abc"], "expected a number"),
    ("benchmark.py", ["--scaling-repeats", "0"], "--scaling-repeats"),
    ("benchmark.py", ["--only", "sil", "--sil-sim-time", "-5"], "--sil-sim-time"),
    ("benchmark.py", ["--only", "sil", "--sil-sim-time", "nan"], "--sil-sim-time"),
])
def test_bad_options_exit_2_with_one_line(script, args, words):
    out = run(script, *args)
    assert out.returncode == 2
    assert out.stdout == ""
    assert len(out.stderr.strip().splitlines()) == 1 and words in out.stderr
    assert "Traceback" not in out.stderr
