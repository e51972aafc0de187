"""Waypoint logic on small hand-made missions: reach tests, phases, corners turned from
their lead point, loop, mission end, short legs, validation, the reference record and its
cost."""

import math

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
    return fly_mission(corner(turn_deg), GuidanceSettings(**changes), start=(-100.0, 0.0, 0.0))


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


def test_a_waypoint_on_a_straight_line_makes_no_leg_short():
    """Lines of two 70 m halves, 20 m apart. Each half is shorter than a turn diameter
    (77 m), but the waypoint between them is no corner and the reversal at the line's end
    needs only ``R`` (39 m) of the half before it: each half is flown as a line. Nothing
    turns at a middle waypoint, and every waypoint is reached inside its circle. A rule on
    length alone took the halves for short legs: at the middle waypoint it turned toward
    the cross leg and passed the line's end 67 m from it."""
    h = 100.0
    mission = [(0.0, 0.0, h), (0.0, 70.0, h), (0.0, 140.0, h), (20.0, 140.0, h),
               (20.0, 70.0, h), (20.0, 0.0, h), (40.0, 0.0, h), (40.0, 70.0, h),
               (40.0, 140.0, h)]
    settings = GuidanceSettings()
    assert 70.0 < 2.0 * settings.turn_radius_m
    flight = fly_mission(mission, settings, start=(0.0, -150.0))
    assert flight.done
    assert [e.waypoint for e in flight.reach_events] == list(range(len(mission)))
    assert all(e.distance_m <= settings.proximity_radius_m for e in flight.reach_events)
    for middle, course in ((1, 0.5 * math.pi), (4, -0.5 * math.pi), (7, 0.5 * math.pi)):
        k = int(np.flatnonzero(flight.target == middle + 1)[0])  # the middle one reached
        around = slice(k - 20, k + 20)  # 2 s either side
        assert set(flight.phase[around]) == {Phase.STRAIGHT}, f"waypoint {middle}"
        assert set(flight.leg[around]) == {middle - 1, middle}, f"waypoint {middle}"
        assert np.all(np.abs(flight.cross_track_m[around]) <= settings.max_acceptable_cte_m)
        off = np.abs((flight.heading_rad[around] - course + math.pi) % (2 * math.pi) - math.pi)
        assert np.max(off) < math.radians(5.0), f"waypoint {middle}"


def test_wind_estimate_converges():
    guidance = WaypointGuidance(SQUARE)
    for _ in range(300):  # 30 s flying north in a 1 m/s easterly drift
        guidance.update(NavState(0.0, -500.0, 100.0, 13.5, 1.0, 0.0, 13.5))
    assert guidance.wind_estimate_mps == pytest.approx((0.0, 1.0), abs=0.01)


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


# ---------------------------------------------------------------- settings changed in flight


def _flight(guidance, seconds, settings=None, start=(0.0, -300.0), heading=math.pi / 2,
            on_step=None):
    """Fly the kinematic aircraft with ``guidance``; (north, east, reference) per period."""
    from guidance.heading_loop import HeadingLoop
    from guidance.kinematic import KinematicAircraft

    settings = settings or guidance.settings
    aircraft = KinematicAircraft(start[0], start[1], 100.0, heading)
    loop = HeadingLoop(settings)
    rows = []
    for step in range(round(seconds / settings.guidance_period_s)):
        if on_step is not None:
            on_step(step, guidance, loop, aircraft)
        nav = aircraft.nav_state()
        ref = guidance.update(nav)
        phi = loop.update(ref.psi_ref_rad, nav.heading_rad, ref.turn_rate_ref_radps)
        aircraft.advance(phi, ref.h_ref_m, settings.guidance_period_s)
        rows.append((nav.north_m, nav.east_m, ref))
    return rows


def test_retune_before_the_first_update_is_building_with_the_settings():
    tuned = GuidanceSettings(proximity_radius_m=35.0, airspeed_mps=14.0, bank_limit_deg=28.0,
                             turn_rate_limit_dps=17.0, max_acceptable_cte_m=3.0)
    built = _flight(WaypointGuidance(SQUARE, tuned), 150.0)
    retuned_guidance = WaypointGuidance(SQUARE)
    retuned_guidance.retune(tuned)
    retuned = _flight(retuned_guidance, 150.0, tuned)
    assert [r[2] for r in built] == [r[2] for r in retuned]  # every reference, bit for bit
    assert [r[:2] for r in built] == [r[:2] for r in retuned]


def test_a_proximity_radius_changed_in_flight_applies_from_the_next_update():
    def widen(step, guidance, loop, aircraft):
        if step == 250:  # 25 s in, on the first leg, 350 m before its corner
            guidance.retune(GuidanceSettings(proximity_radius_m=60.0))

    guidance = WaypointGuidance(SQUARE)
    _flight(guidance, 120.0, on_step=widen)
    first, corner = guidance.reach_events[0], guidance.reach_events[1]
    assert first.distance_m <= 20.0  # reached with the old radius
    assert 50.0 < corner.distance_m <= 60.0  # the corner with the new one
    plain = WaypointGuidance(SQUARE)
    _flight(plain, 120.0)
    assert plain.reach_events[1].distance_m <= 20.0


def test_the_lead_points_cached_distance_never_changes_a_flight():
    """The lead distance is kept between periods (computed from the turn, airspeed, limits
    and circle): a flight retuned mid-leg to half the turn rate, and resumed from the
    second waypoint later, flies bit for bit as one that recomputes it every period."""
    def events(step, guidance, loop, aircraft, forget):
        if forget:
            guidance.lead_turns.forget_start_distance()  # as if computed anew every period
        if step == 400:  # 40 s in, on the first leg
            guidance.retune(GuidanceSettings(turn_rate_limit_dps=10.0))
        if step == 900:
            guidance.resume(aircraft.nav_state(), 1)

    cached, fresh = WaypointGuidance(SQUARE), WaypointGuidance(SQUARE)
    slow = GuidanceSettings(turn_rate_limit_dps=10.0)
    a = _flight(cached, 200.0, slow, on_step=lambda *x: events(*x, forget=False))
    b = _flight(fresh, 200.0, slow, on_step=lambda *x: events(*x, forget=True))
    assert [r[2] for r in a] == [r[2] for r in b]
    assert [(e.waypoint, e.time_s) for e in cached.reach_events] == [
        (e.waypoint, e.time_s) for e in fresh.reach_events]
    assert len(cached.reach_events) >= 3


def test_a_retune_the_mission_cannot_take_changes_nothing():
    guidance = WaypointGuidance(LINE)
    before = guidance.settings
    with pytest.raises(ValueError, match="shorter than the 450.0 m proximity radius"):
        guidance.retune(GuidanceSettings(proximity_radius_m=450.0))
    with pytest.raises(ValueError, match="guidance_period_s"):
        guidance.retune(GuidanceSettings(guidance_period_s=0.05))
    assert guidance.settings is before


def test_resume_flies_to_the_waypoint_given_then_on():
    guidance = WaypointGuidance(SQUARE)
    rows = _flight(guidance, 25.0)
    assert [e.waypoint for e in guidance.reach_events] == [0]
    last = rows[-1][2]
    # from a point off the mission, with the references flown until now
    away = nav(-150.0, 200.0, 0.3)
    guidance.resume(away, 2, last, (0.4, 0.0))
    assert guidance.target == 2 and guidance.phase is Phase.APPROACH
    assert guidance.wind_estimate_mps == (0.4, 0.0)
    ref = guidance.update(away)
    assert ref.psi_ref_rad == pytest.approx(last.psi_ref_rad, abs=0.05)  # no jump
    assert (ref.leg, ref.target) == (-1, 2)
    rows = _flight(guidance, 200.0, start=(-150.0, 200.0), heading=0.3)
    assert [e.waypoint for e in guidance.reach_events] == [0, 2, 3]
    assert guidance.done
    with pytest.raises(IndexError):
        guidance.resume(away, 4)


def test_resume_inside_the_circle_reaches_it_at_once():
    guidance = WaypointGuidance(SQUARE)
    guidance.resume(nav(5.0, 395.0, math.pi / 2), 1)
    assert [e.waypoint for e in guidance.reach_events] == [1]
    assert guidance.target == 2
    ref = guidance.update(nav(5.0, 396.0, math.pi / 2))
    assert ref.leg == 1 and ref.phase is Phase.TURN


def test_heading_loop_retune_keeps_its_state():
    from guidance.heading_loop import HeadingLoop

    loop = HeadingLoop(GuidanceSettings())
    for _ in range(100):
        phi = loop.update(1.0, 0.0)
    assert phi == pytest.approx(math.radians(30.0))
    loop.retune(GuidanceSettings(bank_limit_deg=20.0, bank_rate_limit_dps=5.0,
                                 turn_rate_limit_dps=15.0))
    phi = loop.update(1.0, 0.0)
    # from where it was, down at the new rate limit toward the new bank limit
    assert phi == pytest.approx(math.radians(30.0 - 0.5))
    for _ in range(30):
        phi = loop.update(1.0, 0.0)
    assert phi == pytest.approx(math.radians(20.0))
