"""Loiter guidance flown by the kinematic aircraft: onto the circle from outside and from its
centre, both directions, in wind; the radius it refuses; continuity from another guidance's
references; settings changed in flight."""

import math

import numpy as np
import pytest

from guidance.heading_loop import HeadingLoop
from guidance.kinematic import KinematicAircraft
from guidance.loiter import LoiterGuidance, min_loiter_radius_m
from guidance.settings import GuidanceSettings
from guidance.waypoints import GuidanceReference, Phase

SETTINGS = GuidanceSettings()


def fly(guidance, aircraft, seconds, settings=SETTINGS):
    """Fly ``seconds``; per period: distance from the centre, bearing from it, the
    reference and the commanded bank."""
    loop = HeadingLoop(settings)
    rows = []
    for _ in range(round(seconds / settings.guidance_period_s)):
        nav = aircraft.nav_state()
        ref = guidance.update(nav)
        phi = loop.update(ref.psi_ref_rad, nav.heading_rad, ref.turn_rate_ref_radps)
        aircraft.advance(phi, ref.h_ref_m, settings.guidance_period_s)
        d_north = aircraft.north_m - guidance.center_north_m
        d_east = aircraft.east_m - guidance.center_east_m
        rows.append((math.hypot(d_north, d_east), math.atan2(d_east, d_north), ref, phi))
    return rows


@pytest.mark.parametrize("clockwise", [True, False])
@pytest.mark.parametrize("wind", [(0.0, 0.0), (1.0, -0.6)])
def test_from_far_away_onto_the_circle(clockwise, wind):
    guidance = LoiterGuidance(SETTINGS, 100.0, -50.0, 120.0, 60.0, clockwise=clockwise)
    aircraft = KinematicAircraft(-400.0, 300.0, 100.0, 0.5, wind_mps=wind)
    rows = fly(guidance, aircraft, 240.0)
    distance = np.array([r[0] for r in rows])
    # it heads for the circle: 640 m away at 13.5 m/s, on it within 60 s
    assert np.argmax(np.abs(distance - 60.0) < 5.0) * 0.1 < 60.0
    settled = distance[1200:]  # the last two minutes, several laps
    assert np.max(np.abs(settled - 60.0)) < 1.0, np.max(np.abs(settled - 60.0))
    # it goes round the way it was told: the bearing from the centre grows clockwise
    bearing = np.unwrap([r[1] for r in rows[1200:]])
    laps = (bearing[-1] - bearing[0]) / (2 * math.pi)
    assert (laps > 0) == clockwise
    assert abs(laps) == pytest.approx(120.0 * 13.5 / (2 * math.pi * 60.0), rel=0.1)
    # on the circle the bank is the coordinated turn's, within the bank limit
    assert max(abs(r[3]) for r in rows) <= math.radians(SETTINGS.bank_limit_deg) + 1e-9
    last = rows[-1][2]
    assert last.phase is Phase.LOITER and (last.leg, last.target) == (-1, -1)
    assert last.cross_track_m == pytest.approx(distance[-2] - 60.0, abs=0.5)
    assert last.h_ref_m == pytest.approx(120.0)  # climbed at the rate limit to the altitude


def test_from_the_centre_out_onto_the_circle():
    guidance = LoiterGuidance(SETTINGS, 0.0, 0.0, 100.0, 80.0)
    aircraft = KinematicAircraft(0.0, 0.0, 100.0, 1.0)
    distance = np.array([r[0] for r in fly(guidance, aircraft, 150.0)])
    assert np.max(np.abs(distance[-600:] - 80.0)) < 1.0


def test_a_circle_tighter_than_the_turn_rate_allows_is_refused():
    smallest = min_loiter_radius_m(SETTINGS)
    assert smallest == pytest.approx(1.25 * 13.5 / math.radians(20.0))
    LoiterGuidance(SETTINGS, 0.0, 0.0, 100.0, smallest)
    for radius in (smallest - 0.1, math.nan, math.inf):
        with pytest.raises(ValueError, match="loiter radius"):
            LoiterGuidance(SETTINGS, 0.0, 0.0, 100.0, radius)


def test_the_references_continue_from_the_guidance_before():
    guidance = LoiterGuidance(SETTINGS, 500.0, 0.0, 100.0, 60.0)
    before = GuidanceReference(14.0, 95.0, 1.2, 0.1, 3, 4, 0.0, Phase.TURN)
    guidance.start(before, (0.5, -0.25))
    aircraft = KinematicAircraft(0.0, 0.0, 95.0, 1.2, airspeed_mps=14.0)
    ref = guidance.update(aircraft.nav_state())
    # one period on from where the other guidance left them: no jump for the heading loop
    assert ref.psi_ref_rad == pytest.approx(1.2, abs=0.05)
    assert ref.u_ref_mps == pytest.approx(14.0, abs=0.06)
    assert ref.h_ref_m == pytest.approx(95.2, abs=1e-9)  # 2 m/s toward 100 m
    assert guidance.wind_estimate_mps[0] == pytest.approx(0.5, abs=0.05)


def test_retune_in_flight():
    guidance = LoiterGuidance(SETTINGS, 0.0, 0.0, 100.0, 60.0)
    aircraft = KinematicAircraft(60.0, 0.0, 100.0, math.pi / 2)
    fly(guidance, aircraft, 20.0)
    faster = GuidanceSettings(airspeed_mps=15.0, turn_rate_limit_dps=18.0)
    guidance.retune(faster)
    ref = guidance.update(aircraft.nav_state())
    assert ref.u_ref_mps == pytest.approx(13.55)  # the airspeed ramps at 0.5 m/s^2
    with pytest.raises(ValueError, match="loiter radius"):
        guidance.retune(GuidanceSettings(turn_rate_limit_dps=10.0))  # needs 97 m
    assert guidance.settings is faster
    with pytest.raises(ValueError, match="guidance_period_s"):
        guidance.retune(GuidanceSettings(guidance_period_s=0.2))
