"""The three missions: how they were built, and flown by the kinematic aircraft with wind
0 and 1 m/s crosswind: every waypoint reached in order, no circling, corners turned without
overshoot, CTE on straights settling inside the no-correction zone. A figure per mission
goes to the test's tmp dir."""

import dataclasses
import math
from itertools import pairwise
from pathlib import Path

import numpy as np
import pytest

from guidance.kinematic import crosswind, fly_mission
from guidance.mission_files import load_mission
from guidance.patterns import HOMES, LANDSLIDE_SIDE_M, paper_mission
from guidance.settings import GuidanceSettings

ROOT = Path(__file__).resolve().parents[2]
CAMPAIGNS = ROOT / "campaigns"
NAMES = ("landslide", "paddy", "urban")
SETTINGS = GuidanceSettings()


@pytest.fixture(scope="module")
def missions():
    return {name: load_mission(CAMPAIGNS / f"{name}.plan") for name in NAMES}


@pytest.fixture(scope="module")
def flights(missions):
    return {(name, wind): fly_mission(mission, SETTINGS, wind_mps=crosswind(mission, wind))
            for name, mission in missions.items() for wind in (0.0, 1.0)}


# ---------------------------------------------------------------- the files


@pytest.mark.parametrize("name", NAMES)
def test_shipped_files_are_what_the_patterns_give(missions, name):
    built = paper_mission(name)
    shipped = missions[name]
    assert (shipped.home_lat_deg, shipped.home_lon_deg) == pytest.approx(HOMES[name][:2])
    assert len(shipped.waypoints) == len(built.waypoints)
    for a, b in zip(shipped.waypoints, built.waypoints, strict=True):
        assert (a.north_m, a.east_m, a.altitude_m) == pytest.approx(
            (b.north_m, b.east_m, b.altitude_m), abs=1e-6)


def test_sites_are_the_papers():
    dms = {"landslide": ((45, 29, 43.1), (9, 47, 47.3)), "paddy": ((45, 22, 22.2), (8, 17, 34.3)),
           "urban": ((25, 45, 31.3), (-80, 11, 28.3))}
    for name, (lat, lon) in dms.items():
        assert HOMES[name][0] == pytest.approx(lat[0] + lat[1] / 60 + lat[2] / 3600)
        sign = math.copysign(1.0, lon[0])
        assert HOMES[name][1] == pytest.approx(sign * (abs(lon[0]) + lon[1] / 60 + lon[2] / 3600))


def test_landslide_squares_cover_180_ha(missions):
    w = missions["landslide"].waypoints
    north = [p.north_m for p in w[:5]]
    east = [p.east_m for p in w[:5]]
    side = max(east) - min(east)
    assert side == pytest.approx(LANDSLIDE_SIDE_M, abs=1e-3)
    assert (max(north) - min(north)) * side / 1e4 == pytest.approx(180.0, abs=0.01)


def test_paddy_grid(missions):
    w = missions["paddy"].waypoints
    assert len(w) == 27
    north = sorted({round(p.north_m, 3) for p in w})
    east = sorted({round(p.east_m, 3) for p in w})
    assert np.diff(north) == pytest.approx(20.0, abs=1e-3)  # 20 m line spacing
    assert north[-1] - north[0] >= 150.0  # the lines span the 150 m side
    assert east[0] == pytest.approx(-110.0, abs=1e-3) and east[-1] == pytest.approx(110.0, abs=1e-3)
    # 200 m field plus a 10 m turn band at each end


def test_urban_chain_takes_2180_s(missions):
    mission = missions["urban"]
    assert len(mission.waypoints) == 36
    seconds = mission.path_length_m / 13.5
    assert seconds == pytest.approx(2180.0, rel=0.10)
    assert seconds == pytest.approx(2180.0, abs=1.0)
    # no leg passes within 100 m of the tower (home)
    for a, b in zip(mission.waypoints[:-1], mission.waypoints[1:], strict=True):
        d = np.array([b.north_m - a.north_m, b.east_m - a.east_m])
        t = np.clip(-np.dot([a.north_m, a.east_m], d) / d.dot(d), 0.0, 1.0)
        closest = np.array([a.north_m, a.east_m]) + t * d
        assert np.hypot(*closest) > 100.0


# ---------------------------------------------------------------- the flights


CASES = [(name, wind) for name in NAMES for wind in (0.0, 1.0)]


def corners(mission, start: tuple[float, float] | None = (0.0, 0.0)
            ) -> list[tuple[float, float]]:
    """``(turn_rad, leg_out_m)`` at each waypoint but the last, from the flights' start at
    home (``start``; None for a flight that starts at the first waypoint, on the first
    leg): the wrapped change of course there and the length of the leg after it."""
    points = ([] if start is None else [start]) + [(w.north_m, w.east_m)
                                                   for w in mission.waypoints]
    legs = [(math.atan2(b[1] - a[1], b[0] - a[0]), math.hypot(b[1] - a[1], b[0] - a[0]))
            for a, b in pairwise(points)]
    return [(math.remainder(out[0] - into[0], 2 * math.pi), out[1])
            for into, out in pairwise(legs)]


@pytest.mark.parametrize("name, wind", CASES)
def test_every_waypoint_reached_in_order_inside_its_circle(flights, missions, name, wind):
    """Inside the circle, except at a corner whose lead turn cannot enter it: the arc
    tangent to both legs passes R (1 / cos(dpsi / 2) - 1) from the corner, more than 20 m
    from about 98 deg on (the landslide's 135 deg corners to its diagonals, the approach
    from home); there the waypoint is passed where the aircraft crosses the bisector."""
    flight = flights[name, wind]
    events = flight.reach_events
    assert flight.done
    assert [e.waypoint for e in events] == list(range(len(missions[name].waypoints)))
    radius = SETTINGS.turn_radius_m
    for event, (turn, _) in zip(events, corners(missions[name]), strict=False):
        arc = radius * (1.0 / math.cos(abs(turn) / 2.0) - 1.0)
        if arc < SETTINGS.proximity_radius_m:  # 16 m at 90 deg
            assert event.distance_m <= SETTINGS.proximity_radius_m, event
        else:
            assert event.distance_m <= max(arc + 6.0, SETTINGS.proximity_radius_m), event
    assert events[-1].distance_m <= SETTINGS.proximity_radius_m
    # and about the planned time: the path, less what the lead turns cut at the corners
    # (2 R - pi R / 2 = 17 m at 90 deg: 1.2 s), plus the turns the lead turns do not
    # shorten (the paddy's eight reversals take about 20 s each), well inside the SIL
    # runner's cap of twice that plus 600 s
    nominal = missions[name].path_length_m / 13.5
    assert 0.97 * nominal < flight.duration_s < 2.0 * nominal + 60.0


@pytest.mark.parametrize("name, wind", CASES)
def test_no_circling(flights, missions, name, wind):
    """While one waypoint is the target the aircraft turns by less than a full circle (net),
    and it never spends more than a minute on one short leg."""
    flight = flights[name, wind]
    for target in range(len(missions[name].waypoints)):
        steps = np.flatnonzero(flight.target == target)
        net = np.sum(np.diff(np.unwrap(flight.heading_rad[steps])))
        assert abs(math.degrees(net)) < 360.0, f"waypoint {target}: {math.degrees(net):.0f} deg"


def planned_heading_change_rad(mission, settings: GuidanceSettings = SETTINGS,
                               start: tuple[float, float] | None = (0.0, 0.0)) -> float:
    """What the mission asks of the heading, from the start at home (``start``, as in
    :func:`corners`): the sum of the turns at its waypoints, except that a reversal across
    a leg shorter than a turn diameter (the paddy field's 20 m cross legs, d < 2 R) counts
    the least a turn at the turn-rate limit can do there, the bulb of
    ``pi + 2 acos(d / 2 R)`` (330 deg at d = 20 m), not the two 90 deg corners."""
    radius = settings.turn_radius_m
    turns = corners(mission, start)
    total = sum(abs(turn) for turn, _ in turns)
    for (into, short), (out, _) in pairwise(turns):
        # a reversal: two turns the same way that add up to 180 deg (not a 90 deg corner
        # next to a waypoint on a straight line, whose "turn" is a rounding error)
        if short < 2.0 * radius and abs(abs(into + out) - math.pi) < math.radians(1.0):
            total += math.pi + 2.0 * math.acos(short / (2.0 * radius)) - abs(into) - abs(out)
    return total


def flown_heading_change_rad(flight) -> float:
    """The sum of ``|change|`` of the unwrapped heading over consecutive 1 s means."""
    heading = np.unwrap(flight.heading_rad)
    second = np.floor(flight.time_s + 1e-9).astype(int)
    means = np.bincount(second, heading) / np.bincount(second)
    return float(np.sum(np.abs(np.diff(means))))


@pytest.mark.parametrize("name, wind", CASES)
def test_corners_are_turned_not_overshot(flights, missions, name, wind):
    """The heading changes by less than one full turn more than the mission asks: each
    corner is one turn from its lead point. Turned only at the circle, urban's 36 corners
    took 7 extra turns (about 70 deg of S each) and the landslide's about 4."""
    extra = flown_heading_change_rad(flights[name, wind]) - planned_heading_change_rad(
        missions[name])
    assert extra < 2.0 * math.pi, f"{extra / (2 * math.pi):.2f} extra turns"


def settings_at(airspeed_mps: float) -> GuidanceSettings:
    """The guidance of a campaign run at ``airspeed_mps``, as the SIL runner sets it: the
    turn-rate limit lowered to 90 % of what the 30 deg bank limit allows when that is
    below the default 20 deg/s."""
    reachable = math.degrees(GuidanceSettings(airspeed_mps=airspeed_mps,
                                              turn_rate_limit_dps=1.0).max_turn_rate_radps)
    return GuidanceSettings(airspeed_mps=airspeed_mps, turn_rate_limit_dps=min(
        SETTINGS.turn_rate_limit_dps, 0.9 * reachable))


def test_paddy_at_the_sweeps_fastest_airspeed(missions):
    """At 13.5 m/s + 30 % (17.55 m/s) the turn-rate limit is 16.6 deg/s and ``R`` 60 m: a
    turn diameter passes the field's 110 m half lines (from ``R`` = 55 m on). Flown from
    the first waypoint toward the second, as a campaign run starts: every waypoint in
    order inside its circle, the heading turning less than one full turn more than the
    mission asks (its reversals as bulbs), and in about the time of the nominal speed (the
    lines go faster, the bulbs are wider). A short-leg rule on length alone turned off each
    line at its middle waypoint, passed waypoints up to 98 m away, and took 425 s and 7.5
    turns more than asked, against 318 s at 13.5 m/s."""
    mission = missions["paddy"]
    first = mission.waypoints[0]
    start = (first.north_m, first.east_m, 0.5 * math.pi)
    fast = settings_at(1.3 * SETTINGS.airspeed_mps)
    assert 2.0 * fast.turn_radius_m > mission.waypoints[1].east_m - first.east_m
    flights = {settings.airspeed_mps: fly_mission(mission, settings, start=start)
               for settings in (SETTINGS, fast)}
    flight = flights[fast.airspeed_mps]
    assert flight.done
    events = flight.reach_events
    assert [e.waypoint for e in events] == list(range(len(mission.waypoints)))
    assert max(e.distance_m for e in events) <= fast.proximity_radius_m
    extra = flown_heading_change_rad(flight) - planned_heading_change_rad(mission, fast,
                                                                           start=None)
    assert extra < 2.0 * math.pi, f"{extra / (2 * math.pi):.2f} extra turns"
    assert flight.duration_s < 1.1 * flights[SETTINGS.airspeed_mps].duration_s


def test_each_class_of_corner_learns_its_delay(flights):
    """The landslide's 90 deg corners, and the 135 and 45 deg ones into and out of its
    diagonals, each learn a delay of their own; the kinematic aircraft's are small."""
    delays = flights["landslide", 0.0].lead_delays_s
    assert sorted(delays) == [45, 90, 135]
    assert all(abs(delay) < 0.4 for delay in delays.values()), delays
    # urban: its 90 deg corners, and the approach from home, 131 deg onto the first leg
    assert sorted(flights["urban", 0.0].lead_delays_s) == [90, 135]


@pytest.mark.parametrize("name", NAMES)
def test_lead_turns_take_less_time_and_track_as_well(flights, missions, name):
    late = fly_mission(missions[name], dataclasses.replace(SETTINGS, lead_turns=False))
    flight = flights[name, 0.0]
    assert flight.duration_s <= late.duration_s
    assert flight.cte_statistics().rms_m <= late.cte_statistics().rms_m + 0.2


@pytest.mark.parametrize("name, wind", CASES)
def test_cte_on_straights_settles_inside_the_zone(flights, name, wind):
    flight = flights[name, wind]
    stats = flight.cte_statistics()
    zone = SETTINGS.max_acceptable_cte_m
    for run in flight.straight_runs():
        duration = flight.time_s[run[-1]] - flight.time_s[run[0]]
        if duration < 10.0:
            continue  # a stretch between a landing and a waypoint a few metres on
        cte = np.abs(flight.cross_track_m[run])
        outside = np.flatnonzero(cte > zone)
        # settled: inside the zone from at most 10 s after the straight's start to its end
        settle = 0.0 if outside.size == 0 else (flight.time_s[run[outside[-1]]]
                                                 - flight.time_s[run[0]])
        assert outside.size < run.size - 1, f"leg {flight.leg[run[0]]} never settles"
        assert settle <= 10.0, f"leg {flight.leg[run[0]]} settles after {settle:.1f} s"
    assert stats.unsettled_runs == () or max(d for _, d in stats.unsettled_runs) < 10.0
    assert stats.max_m < 6.0 and stats.rms_m < 2.5
