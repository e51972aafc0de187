"""Flight-log CSV, metrics with hand-computed oracles, run records and the summary."""

import json
import math

import numpy as np
import pytest

from campaigns.sil.flight_log import COLUMNS, FlightLog, read_log
from campaigns.metrics import DEVIATION_BOUNDS, STRAIGHT_PHASE, compute_metrics
from campaigns.montecarlo import draw_runs
from campaigns.records import RunRecord, completed_indices, run_paths, summarize
from campaigns.settings import CampaignSettings


def synthetic_log(n=4):
    data = np.zeros((n, len(COLUMNS)))
    log = FlightLog(COLUMNS, data)
    col = COLUMNS.index
    data[:, col("time_s")] = np.arange(n) * 0.1
    data[:, col("phase")] = [1, STRAIGHT_PHASE, STRAIGHT_PHASE, 1][:n]
    data[:, col("cte_m")] = [100.0, 3.0, -4.0, 50.0][:n]  # turns (phase 1) excluded
    data[:, col("du_mps")] = [0.0, 2.5, -1.0, -3.0][:n]  # 2 of 4 outside +-2
    data[:, col("dphi_rad")] = [0.0, 0.05, 0.11, 0.0][:n]  # 1 of 4 outside +-0.1
    data[:, col("battery_soc_pct")] = [100.0, 99.9, 99.8, 99.5][:n]
    data[:, col("qp_long_solve_s")] = [1e-3, 2e-3, 3e-3, 4e-3][:n]
    data[:, col("qp_lat_solve_s")] = [5e-3, 6e-3, 7e-3, 8e-3][:n]
    data[:, col("fallbacks")] = [0, 1, 0, 2][:n]
    data[:, col("loop_long_kind")] = [0, 0, 0, 2][:n]
    data[:, col("loop_lat_kind")] = [-1, 1, 0, 1][:n]
    data[:, col("active_waypoint")] = [0, 1, 1, 2][:n]
    data[:, col("waypoints_reached")] = [1, 2, 2, 3][:n]
    data[:, col("mission_done")] = [0, 0, 0, 1][:n]
    data[:, col("compute_s")] = 0.01
    data[:, col("lat_deg")] = 45.123456789
    return log


def test_metrics_hand_computed():
    m = compute_metrics(synthetic_log())
    assert m.cte_rms_m == pytest.approx(math.sqrt((9 + 16) / 2), rel=1e-12)
    assert m.cte_max_m == 4.0
    assert m.violation_fraction["du_mps"] == 0.5
    assert m.violation_fraction["dphi_rad"] == 0.25
    assert m.violation_fraction["dh_m"] == 0.0
    assert m.violation_max["du_mps"] == 3.0
    assert m.battery_used_pct == pytest.approx(0.5)
    assert m.qp_median_ms == pytest.approx(4.5)
    assert m.qp_p99_ms == pytest.approx(np.percentile(np.arange(1, 9), 99))
    assert m.fallbacks == 3 and m.waypoints_reached == 3 and m.mission_completed
    assert m.compute_s == pytest.approx(0.04) and m.samples == 4
    assert set(m.violation_fraction) == set(DEVIATION_BOUNDS)


def test_csv_round_trip_keeps_ten_digits_and_integers(tmp_path):
    log = synthetic_log()
    path = tmp_path / "run_000.csv"
    log.write_csv(path)
    text = path.read_text().splitlines()
    assert text[0] == ",".join(COLUMNS) and len(text) == 5
    assert {"loop_long_kind", "loop_lat_kind"} <= set(text[0].split(","))
    lat = text[0].split(",").index("loop_lat_kind")
    assert [row.split(",")[lat] for row in text[1:]] == ["-1", "1", "0", "1"]  # integers
    back = read_log(path)
    assert back.columns == COLUMNS
    np.testing.assert_allclose(back.data, log.data, rtol=1e-9, atol=0)
    assert [p.name for p in tmp_path.iterdir()] == ["run_000.csv"]  # no temp file left


def _settings(tmp_path, runs=3):
    return CampaignSettings(scenario="t", mission_path=str(tmp_path / "m.plan"), runs=runs)


def test_summary_is_derived_from_run_files(tmp_path):
    settings = _settings(tmp_path)
    (tmp_path / "runs").mkdir()
    specs = draw_runs(settings)
    m = compute_metrics(synthetic_log())
    for spec in specs[:2]:
        csv_path, json_path = run_paths(tmp_path, spec.index)
        synthetic_log().write_csv(csv_path)
        RunRecord(spec, "completed", "", 2.0, m).write(json_path)
    csv_path, json_path = run_paths(tmp_path, 2)
    RunRecord(specs[2], "failed", "PlantDivergence: stall", 1.0, None).write(json_path)
    summary = summarize(tmp_path, settings)
    json.dumps(summary, allow_nan=False)  # valid JSON, no NaN
    assert [r["status"] for r in summary["runs"]] == ["completed", "completed", "failed"]
    assert summary["runs"][2]["reason"] == "PlantDivergence: stall"
    agg = summary["aggregate"]
    assert (agg["completed"], agg["failed"], agg["runs"]) == (2, 1, 3)
    assert agg["violation_fraction"]["du_mps"] == 0.5
    assert agg["real_time_factor"]["mean"] == pytest.approx(0.3 / 2.0)
    assert summary["runs"][0]["mass_scale"] == specs[0].mass_scale
    assert completed_indices(tmp_path, 3) == {0, 1}
    # a record claiming completion without its log is not complete
    run_paths(tmp_path, 1)[0].unlink()
    assert completed_indices(tmp_path, 3) == {0}


def test_summary_gives_every_run_its_loop_steps_and_pools_the_completed(tmp_path):
    settings = _settings(tmp_path, runs=4)
    (tmp_path / "runs").mkdir()
    specs = draw_runs(settings)
    m = compute_metrics(synthetic_log())
    steps = [{"longitudinal": {"hard": 9, "soft": 0, "feedback": 1},
              "lateral": {"hard": 6, "soft": 3, "feedback": 1}},
             {"longitudinal": {"hard": 30, "soft": 0, "feedback": 0},
              "lateral": {"hard": 20, "soft": 10, "feedback": 0}},
             {"longitudinal": {"hard": 1, "soft": 0, "feedback": 99},  # failed: not pooled
              "lateral": {"hard": 0, "soft": 0, "feedback": 100}}]
    for spec, status, counts in zip(specs, ["completed", "completed", "failed"], steps):
        csv_path, json_path = run_paths(tmp_path, spec.index)
        synthetic_log().write_csv(csv_path)
        RunRecord(spec, status, "", 2.0, m, {"loop_steps": counts}).write(json_path)
    # run 3: no record at all (a campaign killed before it)
    summary = summarize(tmp_path, settings)
    json.dumps(summary, allow_nan=False)
    assert [r["loop_steps"] for r in summary["runs"]] == steps + [None]
    agg = summary["aggregate"]
    assert agg["loop_steps"] == {"longitudinal": {"hard": 39, "soft": 0, "feedback": 1},
                                 "lateral": {"hard": 26, "soft": 13, "feedback": 1}}
    assert agg["loop_step_shares"]["longitudinal"] == {"hard": 39 / 40, "soft": 0.0,
                                                       "feedback": 1 / 40}
    assert agg["loop_step_shares"]["lateral"] == {"hard": 26 / 40, "soft": 13 / 40,
                                                  "feedback": 1 / 40}


def test_summary_of_records_without_loop_steps(tmp_path):
    """Records written before the counts (e.g. tests/reference): null per run, and no
    shares rather than zeros."""
    settings = _settings(tmp_path, runs=1)
    (tmp_path / "runs").mkdir()
    csv_path, json_path = run_paths(tmp_path, 0)
    synthetic_log().write_csv(csv_path)
    RunRecord(draw_runs(settings)[0], "completed", "", 2.0,
              compute_metrics(synthetic_log())).write(json_path)
    summary = summarize(tmp_path, settings)
    assert summary["runs"][0]["loop_steps"] is None
    agg = summary["aggregate"]
    assert agg["loop_steps"]["lateral"] == {"hard": 0, "soft": 0, "feedback": 0}
    assert agg["loop_step_shares"] == {"longitudinal": {"hard": None, "soft": None,
                                                        "feedback": None},
                                       "lateral": {"hard": None, "soft": None,
                                                   "feedback": None}}


def test_planned_turn_and_extra_heading_turns_closed_form():
    import math

    from campaigns.metrics import extra_heading_turns, planned_turn_rad

    # an open square: three 90 degree corners
    assert math.isclose(planned_turn_rad([0, 100, 100, 0, 0], [0, 0, 100, 100, 0]), 1.5 * math.pi)
    # a heading that turns a whole circle more than the planned quarter turn
    psi = np.linspace(0.0, 2.5 * math.pi, 1001)
    psi = (psi + math.pi) % (2 * math.pi) - math.pi        # as logged: wrapped
    extra = extra_heading_turns(psi, 0.5 * math.pi)
    assert abs(extra - 1.0) < 0.03          # 1 s means lose half a second at each end
    assert math.isnan(extra_heading_turns(psi, float("nan")))


def test_straight_leg_wander_is_split_from_the_turns():
    """A quarter turn flown exactly, then a straight leg whose heading swings +-2 deg with a
    20 s period: the wander is the straight leg's total variation of the 1 s means, the
    turns' part of the extra is ~0, and the two parts add up to the extra."""
    import math

    from campaigns.metrics import (STRAIGHT_PHASE, extra_heading_turns,
                                   straight_heading_wander_turns)

    t = np.arange(0.0, 200.0, 0.1)
    turn = t < 20.0
    psi = np.where(turn, 0.5 * math.pi * t / 20.0,
                   0.5 * math.pi + math.radians(2.0) * np.sin(2 * math.pi * (t - 20.0) / 20.0))
    phase = np.where(turn, 1, STRAIGHT_PHASE)
    wander = straight_heading_wander_turns(psi, phase)
    expected = 9 * 4 * math.radians(2.0) / (2 * math.pi)   # 9 periods, 4 x 2 deg each
    assert abs(wander - expected) < 0.1 * expected
    extra = extra_heading_turns(psi, 0.5 * math.pi)
    assert abs((extra - wander)) < 0.01
    # the same leg flown straight: no wander
    flat = np.where(turn, psi, 0.5 * math.pi)
    assert straight_heading_wander_turns(flat, phase) < 1e-12


def test_track_hold_wander_counts_the_straight_window_pairs():
    """The yardstick is the rate times the pairs of straight 1 s windows: the 180 windows of
    the straight leg above make 179 pairs; NaN without a rate."""
    import math

    from campaigns.metrics import STRAIGHT_PHASE, straight_track_hold_wander_turns

    phase = np.where(np.arange(0.0, 200.0, 0.1) < 20.0, 1, STRAIGHT_PHASE)
    rate = math.radians(0.15)
    assert straight_track_hold_wander_turns(phase, rate) == pytest.approx(
        rate * 179 / (2 * math.pi))
    assert math.isnan(straight_track_hold_wander_turns(phase, float("nan")))


def test_a_reversal_across_a_lane_narrower_than_two_radii_is_planned_as_its_bulb():
    import math

    from campaigns.metrics import planned_turn_rad

    # lawnmower: 200 m north, 20 m east, 200 m south, 20 m east, 200 m north
    north, east = [0, 200, 200, 0, 0, 200], [0, 0, 20, 20, 40, 40]
    assert math.isclose(planned_turn_rad(north, east), 4 * 0.5 * math.pi)  # turns on the spot
    radius = 38.7
    bulb = math.pi + 2.0 * math.acos(20.0 / (2.0 * radius))
    assert math.isclose(planned_turn_rad(north, east, radius), 2 * bulb)
    assert math.degrees(bulb) == pytest.approx(330.0, abs=0.5)
    # lanes wider than two radii: the corners' 180 deg per reversal, as without a radius
    assert math.isclose(planned_turn_rad(north, east, 9.0), 2 * math.pi)
    # an open square whose sides fit two turns: its corners, 270 deg
    assert math.isclose(planned_turn_rad([0, 100, 100, 0, 0], [0, 0, 100, 100, 0], 40.0),
                        1.5 * math.pi)
