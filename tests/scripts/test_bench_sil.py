"""scripts/bench_sil.py on a few simulated seconds: every figure is there and positive."""

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "scripts"))

from bench_sil import run_benchmarks  # noqa: E402


def test_a_short_flight_gives_every_ratio():
    result = run_benchmarks(sim_time_s=3.0)
    assert result["sim_time_s"] == pytest.approx(3.0, abs=0.11)
    for key in ("real_time_factor", "loop_without_autopilot_over_bare", "sil_over_bare",
                "jsbsim_in_flight_over_bare", "bare_jsbsim_wall_s"):
        assert result[key] > 0.0, key
    # the loop is inside the flight, the setup around it: both positive, summing to it
    assert 0.0 < result["loop_s"] < result["sil_wall_s"]
    assert result["loop_s"] > result["autopilot_s"]  # the autopilot's steps are in the loop
    assert result["flight_setup_s"] > 0.0
    assert result["loop_s"] + result["flight_setup_s"] == pytest.approx(result["sil_wall_s"])
    assert result["flight_without_autopilot_over_bare"] > \
        result["loop_without_autopilot_over_bare"]
    assert "scaling" not in result          # scaling_runs = 0


def test_no_scaling_pair_is_an_error():
    with pytest.raises(ValueError, match="scaling_repeats"):
        run_benchmarks(scaling_repeats=0)
