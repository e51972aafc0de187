"""Waypoint logic on small hand-made missions: reach tests, phases, loop, mission end,
short legs, validation, the reference record and its cost."""

import math
import time

import numpy as np
import pytest

from guidance.kinematic import fly_mission
from guidance.settings import GuidanceSettings
from guidance.waypoints import GuidanceReference, NavState, Phase, WaypointGuidance

SQUARE = [(0.0, 0.0, 100.0), (0.0, 400.0, 100.0), (400.0, 400.0, 100.0), (400.0, 0.0, 100.0)]


def nav(north, east, heading=0.0, speed=13.5, altitude=100.0):
    return NavState(north, east, altitude, speed * math.cos(heading), speed * math.sin(heading),
                    heading, speed)


def test_validation():
    with pytest.raises(ValueError, match="at least 2"):
        WaypointGuidance([(0.0, 0.0, 100.0)])
    with pytest.raises(ValueError, match=r"waypoint 1 to waypoint 2 is 10\.0 m"):
        WaypointGuidance([(0.0, 0.0, 100.0), (0.0, 100.0, 100.0), (0.0, 110.0, 100.0)])
    # the closing leg counts when looping
    short_loop = [(0.0, 0.0, 100.0), (0.0, 200.0, 100.0), (10.0, 5.0, 100.0)]
    WaypointGuidance(short_loop)
    with pytest.raises(ValueError, match="waypoint 2 to waypoint 0"):
        WaypointGuidance(short_loop, loop=True)


def test_approach_then_reach_inside_the_circle():
    guidance = WaypointGuidance(SQUARE)
    ref = guidance.update(nav(0.0, -200.0, math.pi / 2))
    assert (ref.phase, ref.leg, ref.target) == (Phase.APPROACH, -1, 0)
    assert ref.cross_track_m == pytest.approx(0.0)
    ref = guidance.update(nav(0.0, -19.0, math.pi / 2))
    assert (ref.phase, ref.leg, ref.target) == (Phase.STRAIGHT, 0, 1)
    event = guidance.reach_events[0]
    assert (event.waypoint, event.passed) == (0, False)
    assert event.distance_m == pytest.approx(19.0)


def test_finish_line_reaches_a_waypoint_passed_outside_its_circle():
    guidance = WaypointGuidance(SQUARE)
    guidance.update(nav(0.0, -10.0, math.pi / 2))  # engaged inside the first circle
    assert guidance.reach_events[0].waypoint == 0
    for east in np.arange(0.0, 420.0, 1.35):  # 30 m beside the leg: never inside the circle
        ref = guidance.update(nav(-30.0, east, math.pi / 2))
        if ref.target == 2:
            break
    event = guidance.reach_events[1]
    assert event.waypoint == 1 and event.passed and event.distance_m > 20.0
    assert east == pytest.approx(400.0, abs=1.4)


def test_the_reference_record():
    guidance = WaypointGuidance(SQUARE)
    ref = guidance.update(nav(0.0, -300.0, math.pi / 2, altitude=95.0))
    assert isinstance(ref, GuidanceReference)
    assert ref.u_ref_mps == 13.5
    assert ref.h_ref_m == pytest.approx(95.2)  # from the aircraft's altitude, at 2 m/s
    assert -math.pi <= ref.psi_ref_rad < math.pi
    assert ref.phase.label == "approach" and int(Phase.STRAIGHT) == 2
    assert not ref.done


def test_mission_end_and_done_phase():
    flight = fly_mission(SQUARE, start=(0.0, -200.0))
    assert flight.done and flight.phase[-1] == Phase.DONE
    assert [e.waypoint for e in flight.reach_events] == [0, 1, 2, 3]
    assert flight.target[-1] == 3


def test_loop_repeats_the_mission():
    settings = GuidanceSettings()
    flight = fly_mission(SQUARE, settings, loop=True, max_time_s=300.0, start=(0.0, -200.0))
    assert not flight.done
    laps = [e.lap for e in flight.reach_events]
    order = [e.waypoint for e in flight.reach_events]
    assert order[:9] == [0, 1, 2, 3, 0, 1, 2, 3, 0]
    assert laps[:9] == [0, 0, 0, 0, 1, 1, 1, 1, 2]
    assert 3 in set(flight.leg)  # the closing leg, waypoint 3 to 0


def test_a_short_leg_is_flown_through_onto_the_next_line():
    """A 20 m dog-leg between two long legs: the guidance turns straight onto the second
    long leg and reaches the short leg's end on the way, inside its circle."""
    mission = [(0.0, 0.0, 100.0), (0.0, 300.0, 100.0), (20.0, 300.0, 100.0),
               (20.0, 0.0, 100.0)]
    flight = fly_mission(mission, start=(0.0, -150.0))
    assert flight.done
    assert [e.waypoint for e in flight.reach_events] == [0, 1, 2, 3]
    assert all(e.distance_m <= 20.0 for e in flight.reach_events)
    # while waypoint 2 is the target, the line flown (and the CTE) is leg 2's
    while_short = flight.target == 2
    assert set(flight.leg[while_short]) == {2}
    on_line = (flight.target == 3) & (flight.phase == Phase.STRAIGHT)
    assert np.max(np.abs(flight.cross_track_m[on_line])) < 3.0


def test_wind_estimate_converges():
    guidance = WaypointGuidance(SQUARE)
    for _ in range(300):  # 30 s flying north in a 1 m/s easterly drift
        guidance.update(NavState(0.0, -500.0, 100.0, 13.5, 1.0, 0.0, 13.5))
    assert guidance.wind_estimate_mps == pytest.approx((0.0, 1.0), abs=0.01)


def test_an_update_costs_microseconds():
    guidance = WaypointGuidance(SQUARE)
    state = nav(0.0, -50000.0, math.pi / 2)  # a long approach: no turn planned
    guidance.update(state)
    start = time.perf_counter()
    for _ in range(2000):
        guidance.update(state)
    per_update = (time.perf_counter() - start) / 2000
    assert per_update < 50e-6, f"{per_update * 1e6:.1f} us per update"
