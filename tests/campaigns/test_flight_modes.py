"""The navigator of a commanded flight, flown by the kinematic aircraft: AUTO is the mission
guidance bit for bit; RTL, LOITER, GUIDED circle where they should; AUTO resumes the
mission; settings changed in flight; what it refuses."""

import math

import numpy as np
import pytest

from campaigns.sil.flight_modes import DEFAULT_LOITER_RADIUS_M, FlightMode, Navigator
from guidance.heading_loop import HeadingLoop
from guidance.kinematic import KinematicAircraft
from guidance.settings import GuidanceSettings
from guidance.waypoints import Phase, WaypointGuidance

#: Home is the origin; the mission starts 300 m north of it.
SQUARE = [(300.0, 0.0, 100.0), (300.0, 400.0, 100.0), (700.0, 400.0, 100.0),
          (700.0, 0.0, 100.0)]
SETTINGS = GuidanceSettings()


class Flight:
    """The kinematic aircraft flown by a navigator (or a bare mission guidance)."""

    def __init__(self, commandable=True, settings=SETTINGS):
        self.guidance = WaypointGuidance(SQUARE, settings)
        self.heading = HeadingLoop(settings)
        self.steer = (Navigator(self.guidance, self.heading) if commandable
                      else self.guidance)
        self.aircraft = KinematicAircraft(300.0, 0.0, 100.0, math.pi / 2)
        self.references = []
        self.track = []

    def fly(self, seconds):
        for _ in range(round(seconds / 0.1)):
            nav = self.aircraft.nav_state()
            ref = self.steer.update(nav)
            phi = self.heading.update(ref.psi_ref_rad, nav.heading_rad, ref.turn_rate_ref_radps)
            self.aircraft.advance(phi, ref.h_ref_m, 0.1)
            self.references.append(ref)
            self.track.append((self.aircraft.north_m, self.aircraft.east_m))
            if ref.done:
                break
        return self

    def distances_from(self, north, east, last_s):
        track = np.array(self.track[-round(last_s / 0.1):])
        return np.hypot(track[:, 0] - north, track[:, 1] - east)


def test_auto_is_the_mission_guidance_bit_for_bit():
    plain = Flight(commandable=False).fly(200.0)
    commanded = Flight().fly(200.0)
    assert plain.references[-1].done
    assert commanded.references == plain.references
    # named tuples compare as tuples: the records must be the same type too
    assert {type(r) for r in commanded.references} == {type(r) for r in plain.references}
    assert commanded.track == plain.track
    assert commanded.steer.mode is FlightMode.AUTO


def test_rtl_circles_home_then_auto_resumes_the_mission():
    flight = Flight().fly(40.0)  # on the second leg, flying to waypoint 2
    navigator = flight.steer
    assert navigator.target == 2
    navigator.return_home()
    assert navigator.mode is FlightMode.RTL and navigator.goal() == (0.0, 0.0)
    flight.fly(150.0)
    circling = flight.distances_from(0.0, 0.0, 60.0)
    assert np.max(np.abs(circling - DEFAULT_LOITER_RADIUS_M)) < 2.0
    assert flight.references[-1].phase is Phase.LOITER
    assert navigator.target == 2  # where AUTO resumes
    navigator.resume()
    assert navigator.mode is FlightMode.AUTO
    flight.fly(300.0)
    assert [e.waypoint for e in navigator.reach_events] == [0, 1, 2, 3]
    assert flight.references[-1].done


def test_loiter_circles_where_the_aircraft_was():
    flight = Flight().fly(15.0)
    north, east = flight.aircraft.north_m, flight.aircraft.east_m
    flight.steer.loiter_here()
    flight.fly(120.0)
    assert flight.steer.loiter_center()[:2] == pytest.approx((north, east), abs=1.5)
    cn, ce, _, radius = flight.steer.loiter_center()
    assert np.max(np.abs(flight.distances_from(cn, ce, 40.0) - radius)) < 2.0


def test_guided_flies_to_the_point_at_its_altitude_and_radius():
    flight = Flight().fly(5.0)
    navigator = flight.steer
    navigator.reposition(-200.0, 300.0, 140.0, radius_m=90.0, clockwise=False)
    assert navigator.mode is FlightMode.GUIDED
    flight.fly(200.0)
    assert np.max(np.abs(flight.distances_from(-200.0, 300.0, 60.0) - 90.0)) < 2.0
    assert flight.references[-1].h_ref_m == pytest.approx(140.0)
    # counter-clockwise: the bearing from the centre decreases
    track = np.array(flight.track[-300:])
    bearing = np.unwrap(np.arctan2(track[:, 1] - 300.0, track[:, 0] + 200.0))
    assert bearing[-1] < bearing[0]


@pytest.mark.parametrize("args, words", [
    ((30_000.0, 0.0), "30.0 km from home"),
    ((0.0, math.nan), "not a finite position"),
    ((0.0, 100.0, 5.0), "altitude 5.0 m"),
    ((0.0, 100.0, None, 30.0), "loiter_radius_m 30 m"),
])
def test_a_reposition_it_cannot_fly_is_refused_and_changes_nothing(args, words):
    flight = Flight().fly(5.0)
    navigator = flight.steer
    with pytest.raises(ValueError, match=words):
        navigator.reposition(*args)
    assert navigator.mode is FlightMode.AUTO and navigator.loiter is None


def test_a_jump_in_loiter_is_flown_when_auto_resumes():
    flight = Flight().fly(10.0)
    navigator = flight.steer
    navigator.loiter_here()
    navigator.set_target(3)
    assert navigator.mode is FlightMode.LOITER and navigator.target == 3
    flight.fly(5.0)
    navigator.resume()
    flight.fly(200.0)
    assert [e.waypoint for e in navigator.reach_events] == [0, 3]
    with pytest.raises(IndexError):
        navigator.set_target(4)


def test_a_jump_in_auto_is_flown_now():
    flight = Flight().fly(10.0)
    flight.steer.set_target(2)
    flight.fly(100.0)
    assert [e.waypoint for e in flight.steer.reach_events][:2] == [0, 2]


def test_settings_changed_in_flight_and_refused():
    flight = Flight().fly(10.0)
    navigator = flight.steer
    slower = GuidanceSettings(airspeed_mps=12.0, turn_rate_limit_dps=15.0)
    navigator.retune(slower, 80.0)
    assert navigator.guidance.settings is slower and navigator.loiter_radius_m == 80.0
    flight.fly(5.0)
    assert flight.references[-1].u_ref_mps == pytest.approx(12.0)
    navigator.loiter_here()
    assert navigator.loiter.radius_m == 80.0
    # a circle that the new turn rate cannot fly, a radius longer than a leg
    for settings, radius, words in ((GuidanceSettings(turn_rate_limit_dps=8.0), None,
                                     "loiter_radius_m 80 m"),
                                    (GuidanceSettings(proximity_radius_m=500.0), None,
                                     "proximity radius"),
                                    (slower, 20.0, "loiter_radius_m 20 m")):
        with pytest.raises(ValueError, match=words):
            navigator.retune(settings, radius)
        assert navigator.settings is slower and navigator.loiter_radius_m == 80.0
        assert navigator.loiter.settings is slower


def test_stop_ends_the_flight_at_the_next_step():
    flight = Flight().fly(3.0)
    flight.steer.stop()
    flight.fly(10.0)
    assert flight.references[-1].done and len(flight.references) == 31


def test_commands_need_a_flight():
    navigator = Navigator(WaypointGuidance(SQUARE), HeadingLoop(SETTINGS))
    with pytest.raises(RuntimeError, match="not started"):
        navigator.return_home()


class LawFlight(Flight):
    """The kinematic aircraft flown by a navigator over an L1 or NPFG mission guidance, the
    bank chosen as the SIL loop chooses it: the law's own in AUTO, the heading loop's on
    the circles."""

    def __init__(self, law, settings=SETTINGS):
        from guidance.laws import make_guidance

        self.guidance = make_guidance(law, SQUARE, settings)
        self.heading = HeadingLoop(settings)
        self.steer = Navigator(self.guidance, self.heading)
        self.aircraft = KinematicAircraft(300.0, 0.0, 100.0, math.pi / 2)
        self.references, self.track, self.banks, self.modes = [], [], [], []

    def fly(self, seconds):
        for _ in range(round(seconds / 0.1)):
            nav = self.aircraft.nav_state()
            ref = self.steer.update(nav)
            phi = self.steer.bank_ref_rad
            if phi is None:
                phi = self.heading.update(ref.psi_ref_rad, nav.heading_rad,
                                          ref.turn_rate_ref_radps)
            self.aircraft.advance(phi, ref.h_ref_m, 0.1)
            self.references.append(ref)
            self.track.append((self.aircraft.north_m, self.aircraft.east_m))
            self.banks.append(phi)
            self.modes.append(self.steer.mode)
            if ref.done:
                break
        return self


@pytest.mark.parametrize("law", ["l1", "npfg"])
def test_a_path_following_law_flies_auto_and_the_loiter_guidance_the_circles(law):
    flight = LawFlight(law).fly(40.0)
    navigator = flight.steer
    assert navigator.bank_ref_rad == flight.guidance.phi_ref_rad  # AUTO: the law's bank
    target = navigator.target
    navigator.return_home()
    assert navigator.bank_ref_rad is None  # the circle: the heading loop's
    flight.fly(150.0)
    circling = flight.distances_from(0.0, 0.0, 60.0)
    assert np.max(np.abs(circling - DEFAULT_LOITER_RADIUS_M)) < 2.0
    navigator.resume()
    assert navigator.mode is FlightMode.AUTO and navigator.target == target
    flight.fly(400.0)
    assert [e.waypoint for e in navigator.reach_events] == [0, 1, 2, 3]
    assert flight.references[-1].done
    # no jump of the bank reference where the modes change hands
    step = math.radians(SETTINGS.bank_rate_limit_dps) * SETTINGS.guidance_period_s
    assert np.max(np.abs(np.diff(flight.banks))) <= step + 1e-9
    assert FlightMode.RTL in flight.modes


def test_a_path_following_law_takes_settings_changed_in_flight():
    flight = LawFlight("l1").fly(10.0)
    flight.steer.retune(GuidanceSettings(proximity_radius_m=35.0))
    assert flight.guidance.law.waypoint_radius_m == 35.0
    with pytest.raises(ValueError, match="proximity radius"):
        flight.steer.retune(GuidanceSettings(proximity_radius_m=450.0,
                                             max_acceptable_cte_m=2.0))
    with pytest.raises(ValueError, match="guidance_period_s"):
        flight.steer.retune(GuidanceSettings(guidance_period_s=0.2))
    assert flight.guidance.law.waypoint_radius_m == 35.0
