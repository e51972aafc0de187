"""Waypoint logic on small hand-made missions: reach tests, phases, corners turned from
their lead point, loop, mission end, short legs, validation, the reference record and its
cost."""

import math
import time

import numpy as np
import pytest

from guidance.kinematic import fly_mission
from guidance.settings import GuidanceSettings
from guidance.waypoints import GuidanceReference, NavState, Phase, WaypointGuidance

SQUARE = [(0.0, 0.0, 100.0), (0.0, 400.0, 100.0), (400.0, 400.0, 100.0), (400.0, 0.0, 100.0)]
LINE = [(0.0, 0.0, 100.0), (0.0, 400.0, 100.0), (0.0, 800.0, 100.0)]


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


@pytest.mark.parametrize("mission, lead_turns", [
    (LINE, True),  # a waypoint on a straight line: no turn there, lead or not
    (SQUARE, False),  # a corner turned only once its waypoint is reached
])
def test_finish_line_reaches_a_waypoint_passed_outside_its_circle(mission, lead_turns):
    guidance = WaypointGuidance(mission, GuidanceSettings(lead_turns=lead_turns))
    guidance.update(nav(0.0, -10.0, math.pi / 2))  # engaged inside the first circle
    assert guidance.reach_events[0].waypoint == 0
    for east in np.arange(0.0, 420.0, 1.35):  # 30 m beside the leg: never inside the circle
        ref = guidance.update(nav(-30.0, east, math.pi / 2))
        if ref.target == 2:
            break
    event = guidance.reach_events[1]
    assert event.waypoint == 1 and event.passed and event.distance_m > 20.0
    assert east == pytest.approx(400.0, abs=1.4)


def corner(turn_deg: float) -> list[tuple[float, float, float]]:
    """North for 400 m, then 400 m on the course ``turn_deg`` (negative: a left turn)."""
    course = math.radians(turn_deg)
    return [(0.0, 0.0, 100.0), (400.0, 0.0, 100.0),
            (400.0 + 400.0 * math.cos(course), 400.0 * math.sin(course), 100.0)]


def fly_corner(turn_deg: float, **changes):
    """The kinematic aircraft from 100 m before waypoint 0, on the line of the first leg."""
    return fly_mission(corner(turn_deg), GuidanceSettings(**changes), start=(-100.0, 0.0),
                       start_heading_rad=0.0)


def assert_one_turn(flight, turn_deg):
    """The heading reference turns one way through the turn phase and never passes the new
    course; the aircraft's heading passes it by less than 3 deg."""
    sign = math.copysign(1.0, turn_deg)
    turning = flight.phase[1:] == Phase.TURN
    assert np.all(sign * np.diff(np.unwrap(flight.psi_ref_rad))[turning] >= -1e-9)
    course = math.radians(abs(turn_deg))
    assert np.max(sign * flight.psi_ref_rad) <= course + 1e-6
    assert math.degrees(np.max(sign * flight.heading_rad) - course) < 3.0


@pytest.mark.parametrize("turn_deg", [-90.0, 90.0, -45.0])
def test_a_corner_is_one_turn_from_its_lead_point(turn_deg):
    """The turn starts before the circle, about R tan(dpsi / 2) plus the roll-in before the
    corner, and is one turn: the heading reference never passes the next leg's course, the
    aircraft's heading passes it by less than 3 deg, and the aircraft lands on the next
    line inside the no-correction zone. The waypoint is still reached inside its circle."""
    settings = GuidanceSettings()
    flight = fly_corner(turn_deg)
    assert flight.done
    start = np.flatnonzero((flight.phase == Phase.TURN) & (flight.target == 1))[0]
    lead = math.hypot(flight.north_m[start] - 400.0, flight.east_m[start])
    radius = settings.turn_radius_m
    assert radius * math.tan(math.radians(abs(turn_deg)) / 2) + 5.0 < lead
    assert settings.proximity_radius_m < lead < radius * math.tan(
        math.radians(abs(turn_deg)) / 2) + 20.0
    assert_one_turn(flight, turn_deg)
    event = flight.reach_events[1]
    assert event.waypoint == 1 and not event.passed
    on_next = (flight.target == 2) & (flight.phase == Phase.STRAIGHT)
    assert np.max(np.abs(flight.cross_track_m[on_next])) <= settings.max_acceptable_cte_m


def test_without_lead_turns_a_right_angle_is_an_s():
    """The paper's sequence read literally: the turn starts at the circle, 20 m before the
    corner, where a turn of radius 38.7 m cannot land on the next line: the planned turn
    passes the next course by more than 20 deg and comes back. It takes longer."""
    lead = fly_corner(-90.0)
    late = fly_corner(-90.0, lead_turns=False)
    assert math.degrees(-np.min(late.psi_ref_rad) - math.pi / 2) > 20.0
    assert late.reach_events[2].time_s > lead.reach_events[2].time_s + 2.0


def test_a_sharp_corner_is_passed_at_its_bisector():
    """At 135 deg the arc tangent to both legs passes R (1 / cos(67.5 deg) - 1) = 62 m from
    the corner, outside the circle: the waypoint is reached (``passed``) where the aircraft
    crosses the corner's bisector, the middle of the turn. Still one turn, no overshoot."""
    settings = GuidanceSettings()
    flight = fly_corner(-135.0)
    event = flight.reach_events[1]
    assert event.waypoint == 1 and event.passed
    radius = settings.turn_radius_m
    assert event.distance_m == pytest.approx(radius * (1 / math.cos(math.radians(67.5)) - 1),
                                             abs=6.0)
    at = round(event.time_s / settings.guidance_period_s)
    # on the bisector, whose normal is the sum of the legs' unit vectors (1, 0) and
    # (cos, sin)(-135 deg): to within the 1.35 m flown in a guidance period
    normal = (1.0 + math.cos(math.radians(-135.0)), math.sin(math.radians(-135.0)))
    offset = (flight.north_m[at] - 400.0, flight.east_m[at])
    assert 0.0 <= (offset[0] * normal[0] + offset[1] * normal[1]) / math.hypot(*normal) < 1.4
    assert_one_turn(flight, -135.0)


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


def test_the_lead_delay_is_learnt_from_the_aircraft():
    """An aircraft slower to roll (0.6 s instead of 0.3 s) trails the reference's path more
    in a turn; each lead turn's measured trail corrects the delay, and the turns then land
    nearer the line than with the delay kept at its setting."""
    def fly(gain):
        return fly_mission(SQUARE, GuidanceSettings(lead_delay_gain=gain), loop=True,
                           max_time_s=600.0, start=(0.0, -200.0), roll_time_constant_s=0.6)

    learnt, kept = fly(0.5).cte_statistics(), fly(0.0).cte_statistics()
    assert learnt.rms_m < kept.rms_m - 0.2
    assert learnt.max_m < kept.max_m
