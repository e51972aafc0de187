"""scripts/heading_wander.py: the straights' wander split, on a synthetic campaign folder."""

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from campaigns.metrics import STRAIGHT_PHASE, extra_heading_turns
from campaigns.sil.flight_log import COLUMNS, FlightLog

pytestmark = [pytest.mark.integration, pytest.mark.slow]  # subprocesses; slow

REPO = Path(__file__).resolve().parents[2]
SCRIPT = REPO / "scripts" / "heading_wander.py"


def _run_files(folder: Path, index: int, speed_scale: float, swing_hz: float,
               swing_rad: float) -> None:
    """A 300 s straight flight due east at 13.5 m/s whose nose swings at ``swing_hz``
    about a constant reference, the ground track straight: all of the heading's wander is
    the swing."""
    t = np.arange(0.0, 300.0, 0.1)
    data = np.zeros((len(t), len(COLUMNS)))
    col = {name: j for j, name in enumerate(COLUMNS)}
    psi = 0.5 * math.pi + swing_rad * np.sin(2 * math.pi * swing_hz * t)
    data[:, col["time_s"]] = t
    data[:, col["psi_rad"]] = psi
    data[:, col["psi_ref_rad"]] = 0.5 * math.pi
    data[:, col["r_radps"]] = np.gradient(psi, t)
    data[:, col["v_east_mps"]] = 13.5
    data[:, col["phase"]] = STRAIGHT_PHASE
    runs = folder / "runs"
    runs.mkdir(parents=True, exist_ok=True)
    (runs / f"run_{index:03d}.csv").write_text(FlightLog(COLUMNS, data).to_csv_text())
    (runs / f"run_{index:03d}.json").write_text(json.dumps(
        {"index": index, "status": "completed", "speed_scale": speed_scale,
         "extra_heading_turns": extra_heading_turns(psi, 0.0)}))   # nothing planned


def _run(*args):
    return subprocess.run([sys.executable, str(SCRIPT), *map(str, args)], capture_output=True,
                          text=True, timeout=60)


def test_a_nose_swing_is_heading_wander_above_the_cutoff_at_its_frequency(tmp_path):
    folder = tmp_path / "c"
    for index, (speed, hz) in enumerate([(0.8, 0.45), (1.0, 0.55), (1.2, 0.65)]):
        _run_files(folder, index, speed, hz, math.radians(0.5))
    out = _run(folder, "--json")
    assert out.returncode == 0, out.stderr
    result = json.loads(out.stdout)[0]
    for run, hz in zip(result["runs"], (0.45, 0.55, 0.65)):
        # 1 s means of A sin(2 pi f t) swing by A sinc(f), their steps by 2 A sinc(f)
        # sin(pi f), and a step's mean |.| is 2 / pi of that: 299 steps
        a = math.radians(0.5)
        expected = (2 / math.pi) * 2 * a * np.sinc(hz) * math.sin(math.pi * hz) * 299
        assert run["heading_turns"] == pytest.approx(expected / (2 * math.pi), rel=0.1)
        assert run["reference_turns"] < 1e-9 and run["course_turns"] < 1e-9
        # second-order Butterworth at 0.3 Hz, forward and back: |H|^2 = 1 / (1 + (f/fc)^4)
        assert run["above_cutoff_share"] > 1 - 1 / (1 + (hz / 0.3) ** 4) - 0.05
        assert run["lateral_peak_hz"] == pytest.approx(hz, abs=0.05)
        assert run["straight_s"] == 299
        # all straight: the 1 s figure is the wander; 2 s means nearly take the swing out
        # (gain sinc(2 f), at most 0.18 over 0.45-0.65 Hz), and the plan stays 0
        by_mean = run["extra_turns_by_mean_s"]
        assert by_mean["1"] == pytest.approx(run["heading_turns"], rel=1e-6)  # CSV digits
        assert 0.0 < by_mean["2"] < 0.3 * by_mean["1"]
    assert result["median"]["lateral_peak_hz"] == pytest.approx(0.55, abs=0.05)
    table = _run(folder, "--runs").stdout.strip().splitlines()
    assert len(table) == 2 + 1 + 3 and "median of 3" in table[2]
    png = tmp_path / "wander.png"
    out = _run(folder, "--plot", png)
    assert out.returncode == 0, out.stderr
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["c", "wander.png"]  # no leftovers


def test_the_plan_comes_from_the_record_and_flat_runs_are_nan(tmp_path):
    """A quarter turn in the middle, planned: the 1 s figure is the record's and the 2 s one
    extra_heading_turns' own with 2 s means and the same plan (a code assuming no plan
    would be a quarter turn off); a run flown exactly straight has no wander, no peak (NaN,
    null in the JSON), and one with no straight flight NaN wander."""
    t = np.arange(0.0, 300.0, 0.1)
    col = {name: j for j, name in enumerate(COLUMNS)}
    turn = (t >= 140.0) & (t < 150.0)
    swing = math.radians(0.5) * np.sin(2 * math.pi * 0.5 * t)
    psi = 0.5 * math.pi * np.clip((t - 140.0) / 10.0, 0.0, 1.0) + swing
    runs = tmp_path / "c" / "runs"
    runs.mkdir(parents=True)
    for index, (heading, phase) in enumerate([
            (psi, np.where(turn, 1, STRAIGHT_PHASE)),
            (np.zeros_like(t), np.full_like(t, STRAIGHT_PHASE)),
            (psi, np.ones_like(t))]):
        data = np.zeros((len(t), len(COLUMNS)))
        data[:, col["time_s"]] = t
        data[:, col["psi_rad"]] = heading
        data[:, col["psi_ref_rad"]] = heading
        data[:, col["r_radps"]] = np.gradient(heading, t)
        data[:, col["v_east_mps"]] = 13.5
        data[:, col["phase"]] = phase
        (runs / f"run_{index:03d}.csv").write_text(FlightLog(COLUMNS, data).to_csv_text())
        (runs / f"run_{index:03d}.json").write_text(json.dumps(
            {"index": index, "status": "completed", "speed_scale": 1.0,
             "extra_heading_turns": extra_heading_turns(heading, 0.5 * math.pi)}))
    out = _run(tmp_path / "c", "--json", "--runs")
    assert out.returncode == 0, out.stderr
    turned, flat, turning = json.loads(out.stdout)[0]["runs"]
    assert turned["extra_turns_by_mean_s"]["1"] == pytest.approx(
        extra_heading_turns(psi, 0.5 * math.pi), abs=1e-6)
    assert turned["extra_turns_by_mean_s"]["2"] == pytest.approx(
        extra_heading_turns(psi, 0.5 * math.pi, 20), abs=1e-6)
    assert flat["heading_turns"] == 0.0 and flat["lateral_peak_hz"] is None
    assert flat["above_cutoff_share"] is None
    assert turning["straight_s"] == 0.0 and turning["heading_turns"] is None
    assert "NaN" not in out.stdout


def test_bad_input_is_one_line_and_exit_2(tmp_path):
    out = _run(tmp_path / "missing")
    assert out.returncode == 2 and len(out.stderr.strip().splitlines()) == 1
    assert "no such campaign folder" in out.stderr and "Traceback" not in out.stderr
    _run_files(tmp_path / "c", 0, 1.0, 0.5, 0.01)
    out = _run(tmp_path / "c", "--cutoff-hz", "7")
    assert out.returncode == 2 and "--cutoff-hz" in out.stderr and out.stdout == ""
    for bad in (tmp_path / "w.pdf", tmp_path / "nowhere" / "w.png"):
        out = _run(tmp_path / "c", "--plot", bad)
        assert out.returncode == 2 and "--plot" in out.stderr and not bad.exists()
