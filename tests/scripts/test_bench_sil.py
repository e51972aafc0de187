"""scripts/bench_sil.py on a few simulated seconds: every figure is there and positive."""

import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow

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
    # the references replayed fly the recorded flight again, at a cost of its own
    assert result["guidance_replay_same_flight"] is True
    assert result["loop_with_guidance_replayed_over_bare"] > 0.0
    assert result["guidance_share_of_loop_without_autopilot"] < 1.0


def test_no_scaling_pair_is_an_error():
    with pytest.raises(ValueError, match="scaling_repeats"):
        run_benchmarks(scaling_repeats=0)


def test_a_replay_that_differs_is_told(monkeypatch):
    """The replay check compares the flights: bank references handed back 0.05 rad off fly
    another flight, and it says so."""
    import bench_sil
    from campaigns.experiments.compare_controllers import comparison_spec
    from campaigns.scenarios import resolve_scenario
    from campaigns.settings import CampaignSettings

    class Shifted(bench_sil._ReplayingNavigator):
        def __init__(self, recorded):
            recorded.bank_references_rad = [r + 0.05 for r in recorded.bank_references_rad]
            super().__init__(recorded)

    sc = resolve_scenario("urban")
    settings = CampaignSettings(scenario=sc.name, mission_path=str(sc.path), seed=0, runs=1,
                                wind_to_deg=sc.wind_to_deg, max_sim_time_s=3.0)
    spec = comparison_spec(settings, wind_mps=1.0)
    assert bench_sil.guidance_replayed_flight(settings, spec, pairs=1)["same_flight"] is True
    monkeypatch.setattr(bench_sil, "_ReplayingNavigator", Shifted)
    assert bench_sil.guidance_replayed_flight(settings, spec, pairs=1)["same_flight"] is False
