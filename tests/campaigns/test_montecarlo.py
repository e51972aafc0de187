"""The Monte Carlo draw: seeded, independent of the run count, in range, picklable."""

import pickle

import numpy as np

from campaigns.montecarlo import RunSpec, draw_run, draw_runs, run_seed
from campaigns.settings import CampaignSettings


def _settings(**kw):
    base = dict(scenario="s", mission_path="/m.plan", wind_to_deg=30.0)
    base.update(kw)
    return CampaignSettings(**base)


def test_same_seed_same_draw_and_run_i_independent_of_n():
    a = draw_runs(_settings(seed=3, runs=5))
    b = draw_runs(_settings(seed=3, runs=20))
    assert a == b[:5]
    assert draw_runs(_settings(seed=4, runs=5)) != a


def test_run_reproduced_from_its_own_seed():
    spec = draw_runs(_settings(seed=11, runs=4))[2]
    assert spec.seed == run_seed(11, 2)
    assert draw_run(2, spec.seed, 0.3, 1.0, 30.0) == spec


def test_seeds_come_from_seedsequence_spawn():
    children = np.random.SeedSequence(5).spawn(3)
    expected = [int(c.generate_state(1, dtype=np.uint64)[0] >> np.uint64(1)) for c in children]
    assert [s.seed for s in draw_runs(_settings(seed=5, runs=3))] == expected


def test_ranges_and_wind_components():
    specs = draw_runs(_settings(seed=0, runs=400, uncertainty=0.3, wind_max_mps=1.0))
    for name in ("mass_scale", "speed_scale", "inertia_scale"):
        values = np.array([getattr(s, name) for s in specs])
        assert values.min() >= 0.7 and values.max() <= 1.3
        # 400 uniform draws on [0.7, 1.3]: the extremes come within 0.03 of the ends
        assert values.min() < 0.73 and values.max() > 1.27
    wind = np.array([s.wind_mps for s in specs])
    assert np.all(np.abs(wind) <= 1.0) and wind.min() < -0.9 and wind.max() > 0.9
    s = specs[0]
    assert np.isclose(np.hypot(s.wind_north_mps, s.wind_east_mps), abs(s.wind_mps))
    assert np.isclose(np.degrees(np.arctan2(s.wind_east_mps * np.sign(s.wind_mps),
                                            s.wind_north_mps * np.sign(s.wind_mps))), 30.0)
    assert len({s.turbulence_seed for s in specs}) == len(specs)


def test_zero_uncertainty_gives_nominal_factors():
    for s in draw_runs(_settings(runs=3, uncertainty=0.0, wind_max_mps=0.0)):
        assert (s.mass_scale, s.speed_scale, s.inertia_scale, s.wind_mps) == (1, 1, 1, 0)


def test_runspec_pickles():
    spec = draw_runs(_settings(runs=1))[0]
    assert isinstance(spec, RunSpec)
    assert pickle.loads(pickle.dumps(spec)) == spec


def test_a_run_flies_the_design_the_campaign_shipped(monkeypatch):
    """execute_run installs the main process's design instead of loading one (workers of a
    pool or a Dask cluster never compute or read the design)."""
    from campaigns import runner
    from campaigns.sil import loop as sil
    from campaigns.montecarlo import draw_runs
    from campaigns.settings import CampaignSettings

    settings = CampaignSettings(scenario="landslide", mission_path="campaigns/landslide.plan",
                                runs=1, max_sim_time_s=0.5)
    shipped = object()
    seen = {}

    def fake_fly(s, spec, observer=None, navigator=None, autopilot=None):
        seen["design"] = sil.design_for(s)
        raise RuntimeError("stop after the design lookup")

    monkeypatch.setattr(sil, "_DESIGNS", {})
    monkeypatch.setattr(sil, "fly", fake_fly)
    outcome = runner.execute_run(settings, draw_runs(settings)[0], design=shipped)
    assert seen["design"] is shipped
    assert "stop after the design lookup" in outcome.record.reason


def test_a_flight_that_fails_in_its_loop_raises_flight_failed_from_the_error():
    """sil.fly raises FlightFailed from the loop's error, with its message, the log and the
    loop steps flown before it (what the runner and the live vehicle record)."""
    from pathlib import Path

    import pytest

    from aircraft.plant import PlantDivergence
    from campaigns.sil import loop as sil
    from tests.campaigns.doubles import DivergingAutopilot

    plan = Path(__file__).resolve().parents[2] / "campaigns" / "landslide.plan"
    settings = CampaignSettings(scenario="landslide", mission_path=str(plan), runs=1,
                                max_sim_time_s=60.0)
    with pytest.raises(sil.FlightFailed) as caught:
        sil.fly(settings, draw_runs(settings)[0], autopilot=DivergingAutopilot(settings))
    failed = caught.value
    assert isinstance(failed.__cause__, PlantDivergence)
    assert str(failed) == str(failed.__cause__) and "diverged" in str(failed)
    rows = len(failed.partial_log)
    assert 0 < rows and failed.partial_log["time_s"][-1] < 60.0
    for loop in ("longitudinal", "lateral"):
        assert rows <= sum(failed.loop_steps[loop].values()) <= rows + 1
    again = pickle.loads(pickle.dumps(failed))
    assert str(again) == str(failed) and again.loop_steps == failed.loop_steps
    assert np.array_equal(again.partial_log.data, failed.partial_log.data)


def test_fixed_wind_draws_everything_else_as_the_symmetric_draw():
    """wind_draw = "fixed": every run flies wind_max_mps, and its factors and turbulence
    seed are those of the symmetric draw (the guidance comparison's same draws)."""
    fixed = draw_runs(_settings(seed=9, runs=6, wind_max_mps=8.0, wind_draw="fixed"))
    symmetric = draw_runs(_settings(seed=9, runs=6, wind_max_mps=8.0))
    calm = draw_runs(_settings(seed=9, runs=6, wind_max_mps=1.0, wind_draw="fixed"))
    assert all(s.wind_mps == 8.0 for s in fixed)
    assert all(s.wind_mps == 1.0 for s in calm)
    assert any(abs(s.wind_mps) < 8.0 for s in symmetric)
    for a, b, c in zip(fixed, symmetric, calm):
        for name in ("seed", "mass_scale", "speed_scale", "inertia_scale", "turbulence_seed"):
            assert getattr(a, name) == getattr(b, name) == getattr(c, name)


def test_longest_first_orders_by_speed_factor_ascending_ties_by_index():
    from dataclasses import replace

    from campaigns.runner import longest_first

    specs = list(draw_runs(_settings(seed=3, runs=12)))
    specs[7] = replace(specs[7], speed_scale=specs[2].speed_scale)  # a tie
    ordered = longest_first(specs)
    assert sorted(s.index for s in ordered) == list(range(12))
    keys = [(s.speed_scale, s.index) for s in ordered]
    assert keys == sorted(keys)
    assert ordered.index(specs[2]) < ordered.index(specs[7])
    assert [s.index for s in ordered] != list(range(12))  # the draw is not already sorted


def test_a_pool_starts_the_slowest_aircraft_first(monkeypatch, tmp_path):
    """run_campaign hands its pool the runs in longest_first order, and the summary still
    lists them by index."""
    import io
    import json
    from concurrent.futures import Future

    from campaigns import runner
    from campaigns.records import FAILED, RunRecord
    from campaigns.sil import loop as sil

    submitted = []

    class InlinePool:
        def __init__(self, max_workers, initializer=None, initargs=()):
            pass

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            return False

        def shutdown(self, wait=True, cancel_futures=False):
            pass

        def submit(self, fn, settings, spec, telemetry, autopilot_for=None):
            submitted.append(spec.index)
            future = Future()
            future.set_result(runner.RunOutcome(
                RunRecord(spec, FAILED, "not flown", extra={"loop_steps": None}), None))
            return future

    monkeypatch.setattr(sil, "prepare", lambda settings: None)
    monkeypatch.setattr(runner, "ProcessPoolExecutor", InlinePool)
    settings = _settings(seed=11, runs=8, scenario="landslide",
                         mission_path="campaigns/landslide.plan")
    runner.run_campaign(settings, tmp_path, workers=2, progress_stream=io.StringIO())
    specs = draw_runs(settings)
    assert submitted == [s.index for s in runner.longest_first(specs)]
    assert submitted != sorted(submitted)
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert [r["index"] for r in summary["runs"]] == list(range(8))
