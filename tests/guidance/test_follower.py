"""Missions flown by L1 and NPFG (PathFollowingGuidance): the three missions complete in
calm and strong wind, each autopilot's waypoint acceptance, the references given to the
autopilot (u_ref, h_ref as the paper's, phi_ref = atan(a / g) within the heading loop's
limits), phases, and a waypoint that cannot be reached."""

import math
from pathlib import Path

import numpy as np
import pytest

from aircraft.earth import GRAVITY_MPS2
from guidance.kinematic import KinematicAircraft, crosswind, fly_mission
from guidance.laws import make_guidance
from guidance.mission_files import load_mission
from guidance.path_following import (L1Law, NPFGLaw, NPFGSettings, PathFollowingGuidance,
                                     WaypointUnreachable)
from guidance.settings import GuidanceSettings
from guidance.waypoints import NavState, Phase

CAMPAIGNS = Path(__file__).resolve().parents[2] / "campaigns"
SETTINGS = GuidanceSettings()
CORNER = [(0.0, 0.0, 100.0), (200.0, 0.0, 100.0), (200.0, 200.0, 100.0)]  # north, then east


def nav(north, east, heading=0.0, speed=13.5, altitude=100.0):
    return NavState(north, east, altitude, speed * math.cos(heading), speed * math.sin(heading),
                    heading, speed)


@pytest.fixture(scope="module")
def missions():
    return {name: load_mission(CAMPAIGNS / f"{name}.plan")
            for name in ("landslide", "paddy", "urban")}


@pytest.mark.slow
@pytest.mark.parametrize("law", ["l1", "npfg"])
@pytest.mark.parametrize("wind", [0.0, 8.0])
@pytest.mark.parametrize("name", ["landslide", "paddy", "urban"])
def test_the_missions_are_completed_in_calm_and_in_strong_wind(missions, name, wind, law):
    mission = missions[name]
    flight = fly_mission(mission, SETTINGS, wind_mps=crosswind(mission, wind), law=law)
    assert flight.done
    assert [e.waypoint for e in flight.reach_events] == list(range(len(mission.waypoints)))
    # the bank reference stays inside the heading loop's limits
    step = math.radians(SETTINGS.bank_rate_limit_dps) * SETTINGS.guidance_period_s
    assert np.max(np.abs(flight.phi_ref_rad)) <= math.radians(SETTINGS.bank_limit_deg) + 1e-12
    assert np.max(np.abs(np.diff(flight.phi_ref_rad))) <= step + 1e-12
    assert set(np.unique(flight.phase)) <= {int(p) for p in Phase}
    assert np.any(flight.phase == Phase.STRAIGHT)


def test_l1_accepts_inside_the_radius_and_past_the_finish_line():
    guidance = make_guidance("l1", CORNER, SETTINGS)
    guidance.update(nav(0.0, 0.0))  # engaged on the first waypoint
    assert guidance.reach_events[-1].waypoint == 0
    ref = guidance.update(nav(179.0, 0.0))
    assert ref.target == 1  # 21 m short: outside WP_RADIUS = 20 m
    ref = guidance.update(nav(181.0, 0.0))
    assert ref.target == 2 and not guidance.reach_events[-1].passed
    # a second flight passes the corner 40 m abeam: the finish line takes it
    guidance = make_guidance("l1", CORNER, SETTINGS)
    guidance.update(nav(0.0, 0.0))
    ref = guidance.update(nav(199.9, -40.0))
    assert ref.target == 1
    ref = guidance.update(nav(200.1, -40.0))
    assert ref.target == 2 and guidance.reach_events[-1].passed
    assert guidance.reach_events[-1].distance_m == pytest.approx(40.0, abs=0.01)


def test_npfg_accepts_inside_its_switch_distance_and_flies_to_a_passed_waypoint():
    law = NPFGLaw()
    radius = law.acceptance_radius_m(13.5)
    assert radius == pytest.approx(0.32 * 0.7 * 10.0 * 13.5)  # 0.32 e_b, e_b = zeta T V_G
    assert law.acceptance_radius_m(5.0) == pytest.approx(0.32 * 7.0 * 5.0)
    guidance = make_guidance("npfg", CORNER, SETTINGS)
    guidance.update(nav(0.0, 0.0))
    ref = guidance.update(nav(200.0 - radius - 0.1, 0.0))
    assert ref.target == 1
    ref = guidance.update(nav(200.0 - radius + 0.1, 0.0))
    assert ref.target == 2
    # passed 40 m abeam: no finish line, the waypoint is flown to directly
    guidance = make_guidance("npfg", CORNER, SETTINGS)
    guidance.update(nav(0.0, 0.0))
    ref = guidance.update(nav(201.0, -40.0))
    assert ref.target == 1
    bearing = math.atan2(0.0 - -40.0, 200.0 - 201.0)  # from the aircraft to the waypoint
    assert ref.psi_ref_rad == pytest.approx(bearing, abs=1e-9)  # on the line to it, still air


@pytest.mark.parametrize("law", ["l1", "npfg"])
def test_bank_reference_is_atan_of_the_demand_within_the_limits(law):
    guidance = make_guidance(law, CORNER, SETTINGS)
    guidance.update(nav(0.0, 0.0))
    step = math.radians(SETTINGS.bank_rate_limit_dps) * SETTINGS.guidance_period_s
    # 0.3 m beside the line: a small demand, reached at once
    guidance.update(nav(100.0, 0.3))
    wanted = math.atan(guidance.last_command.acceleration_mps2 / GRAVITY_MPS2)
    assert abs(wanted) < step
    assert guidance.phi_ref_rad == pytest.approx(wanted, rel=1e-12)
    # 150 m beside it, heading away: the demand saturates at the bank limit, reached at the
    # bank-rate limit
    guidance = make_guidance(law, CORNER, SETTINGS)
    guidance.update(nav(0.0, 0.0))
    banks = [guidance.phi_ref_rad]
    for _ in range(40):
        guidance.update(nav(100.0, 150.0, heading=math.pi / 2))
        banks.append(guidance.phi_ref_rad)
    assert np.allclose(np.diff(banks)[:20], -step)  # left, toward the line
    assert banks[-1] == pytest.approx(-math.radians(SETTINGS.bank_limit_deg))


@pytest.mark.parametrize("law", ["l1", "npfg"])
def test_airspeed_and_altitude_references_are_the_papers(law):
    """Same rate limits toward the same targets: the same u_ref and h_ref sequences as the
    paper's guidance for the same navigation states."""
    climb = [(0.0, 0.0, 100.0), (400.0, 0.0, 130.0), (400.0, 400.0, 90.0)]
    ours, paper = make_guidance(law, climb, SETTINGS), make_guidance("paper", climb, SETTINGS)
    for k in range(270):  # up to 35 m before the second waypoint: target 1 for both
        state = nav(1.35 * k, 0.0, altitude=100.0)
        a, b = ours.update(state), paper.update(state)
        assert a.target == b.target == 1
        assert (a.u_ref_mps, a.h_ref_m) == (b.u_ref_mps, b.h_ref_m)
    assert a.h_ref_m == 130.0  # 30 m at 2 m/s: reached after 15 s


def test_phases_approach_turn_straight_done():
    guidance = make_guidance("l1", CORNER, SETTINGS)
    ref = guidance.update(nav(-100.0, 0.0))
    assert (ref.phase, ref.leg, ref.target) == (Phase.APPROACH, -1, 0)
    ref = guidance.update(nav(-10.0, 0.0))  # first waypoint: a leg of the same course
    assert (ref.phase, ref.leg, ref.target) == (Phase.STRAIGHT, 0, 1)
    ref = guidance.update(nav(185.0, 0.0))  # the corner: its turn begins
    assert (ref.phase, ref.leg) == (Phase.TURN, 1)
    ref = guidance.update(nav(200.0, 30.0, heading=math.radians(85.0)))
    assert ref.phase is Phase.STRAIGHT  # the course is within 10 deg of the leg's
    ref = guidance.update(nav(200.0, 190.0, heading=math.pi / 2))
    assert ref.done and ref.leg == 1 and ref.target == 2


def test_a_waypoint_that_is_orbited_is_reported():
    """A switch distance of 5 cm is missed (1.35 m flown per period), and a 32 m turn radius
    flying to a point it passed orbits it: after 3 net turns the guidance raises, naming
    the waypoint."""
    law = NPFGLaw(NPFGSettings(switch_distance_multiplier=0.0005))
    guidance = PathFollowingGuidance(CORNER, law, SETTINGS)
    aircraft = KinematicAircraft(0.0, 0.0, 100.0, 0.0)
    with pytest.raises(WaypointUnreachable, match="waypoint 1 not reached after 3.0 turns"):
        for _ in range(3000):
            ref = guidance.update(aircraft.nav_state())
            aircraft.advance(guidance.phi_ref_rad, ref.h_ref_m, 0.1)


def test_validation():
    with pytest.raises(ValueError, match="at least 2"):
        make_guidance("npfg", [(0.0, 0.0, 100.0)])
    with pytest.raises(ValueError, match=r"waypoint 1 to waypoint 2 is 10\.0 m"):
        make_guidance("l1", [(0.0, 0.0, 100.0), (0.0, 100.0, 100.0), (0.0, 110.0, 100.0)])
    assert L1Law(waypoint_radius_m=35.0).acceptance_radius_m(3.0) == 35.0
