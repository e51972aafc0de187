"""The law registry: ``paper`` is the waypoint guidance and its heading loop exactly, the
others are path-following laws, an unknown name is an error."""

import math

import pytest

from guidance.heading_loop import HeadingLoop
from guidance.kinematic import KinematicAircraft
from guidance.laws import GUIDANCE_LAWS, PaperGuidance, make_guidance
from guidance.path_following import L1Law, NPFGLaw, PathFollowingGuidance
from guidance.settings import GuidanceSettings
from guidance.waypoints import WaypointGuidance

MISSION = [(0.0, 0.0, 100.0), (300.0, 0.0, 100.0), (300.0, 300.0, 110.0), (0.0, 300.0, 100.0)]


def test_the_laws_and_their_types():
    assert GUIDANCE_LAWS == ("paper", "l1", "npfg")
    assert isinstance(make_guidance("paper", MISSION), PaperGuidance)
    l1, npfg = make_guidance("l1", MISSION), make_guidance("npfg", MISSION)
    assert isinstance(l1, PathFollowingGuidance) and isinstance(l1.law, L1Law)
    assert isinstance(npfg, PathFollowingGuidance) and isinstance(npfg.law, NPFGLaw)
    assert l1.law.waypoint_radius_m == GuidanceSettings().proximity_radius_m
    with pytest.raises(ValueError, match="expected one of paper, l1, npfg"):
        make_guidance("pid", MISSION)


def test_paper_is_the_waypoint_guidance_and_heading_loop_bit_for_bit():
    """The adapter makes the same calls as the SIL loop made before: every reference and
    every bank reference equal, float for float, on a flight with wind."""
    settings = GuidanceSettings()
    adapter = make_guidance("paper", MISSION, settings)
    guidance, loop = WaypointGuidance(MISSION, settings), HeadingLoop(settings)
    a = KinematicAircraft(-50.0, 10.0, 100.0, 0.1, wind_mps=(1.0, -2.0))
    b = KinematicAircraft(-50.0, 10.0, 100.0, 0.1, wind_mps=(1.0, -2.0))
    for _ in range(1500):
        nav_a, nav_b = a.nav_state(), b.nav_state()
        assert nav_a == nav_b
        ref_a = adapter.update(nav_a)
        ref_b = guidance.update(nav_b)
        phi_b = loop.update(ref_b.psi_ref_rad, nav_b.heading_rad, ref_b.turn_rate_ref_radps,
                            nav_b.airspeed_mps)
        assert ref_a == ref_b and type(ref_a) is type(ref_b)  # named tuples: same type too
        assert adapter.phi_ref_rad == phi_b
        if ref_a.done:
            break
        a.advance(adapter.phi_ref_rad, ref_a.h_ref_m, 0.1)
        b.advance(phi_b, ref_b.h_ref_m, 0.1)
    assert adapter.done and adapter.reach_events == guidance.reach_events
    assert not math.isnan(adapter.phi_ref_rad)
