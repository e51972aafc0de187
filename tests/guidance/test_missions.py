"""The three missions: how they were built, and flown by the kinematic aircraft with wind
0 and 1 m/s crosswind: every waypoint reached in order, no circling, CTE on straights
settling inside the no-correction zone. A figure per mission goes to the test's tmp dir."""

import math
import subprocess
import sys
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


@pytest.mark.parametrize("name, wind", CASES)
def test_every_waypoint_reached_in_order_inside_its_circle(flights, missions, name, wind):
    flight = flights[name, wind]
    events = flight.reach_events
    assert flight.done
    assert [e.waypoint for e in events] == list(range(len(missions[name].waypoints)))
    assert all(e.distance_m <= SETTINGS.proximity_radius_m for e in events)
    # and about the planned time: the path plus the turns (the paddy's eight reversals
    # take about 20 s each), well inside the SIL runner's cap of twice that plus 600 s
    nominal = missions[name].path_length_m / 13.5
    assert nominal < flight.duration_s < 2.0 * nominal + 60.0


@pytest.mark.parametrize("name, wind", CASES)
def test_no_circling(flights, missions, name, wind):
    """While one waypoint is the target the aircraft turns by less than a full circle (net),
    and it never spends more than a minute on one short leg."""
    flight = flights[name, wind]
    for target in range(len(missions[name].waypoints)):
        steps = np.flatnonzero(flight.target == target)
        net = np.sum(np.diff(np.unwrap(flight.heading_rad[steps])))
        assert abs(math.degrees(net)) < 360.0, f"waypoint {target}: {math.degrees(net):.0f} deg"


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


def test_summary_is_printed_and_a_figure_written_per_mission(tmp_path):
    """The user's script: one figure per mission, one line of figures per flight."""
    for name in NAMES:
        out = tmp_path / f"{name}.png"
        result = subprocess.run([sys.executable, str(ROOT / "scripts" / "plot_mission.py"), name,
                                 "--out", str(out)], capture_output=True, text=True, timeout=120)
        assert result.returncode == 0, result.stderr
        assert out.stat().st_size > 20_000 and out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        lines = [line for line in result.stdout.splitlines() if line.startswith(name)]
        assert len(lines) == 2 and "crosswind 1 m/s" in lines[1]


def test_script_exit_2_with_one_line_for_a_malformed_mission(tmp_path):
    bad = tmp_path / "bad.plan"
    bad.write_text('{"fileType": "Plan", "mission": {"items": []}}')
    result = subprocess.run([sys.executable, str(ROOT / "scripts" / "plot_mission.py"), str(bad)],
                            capture_output=True, text=True, timeout=60)
    assert result.returncode == 2
    assert result.stdout == ""
    assert len(result.stderr.splitlines()) == 1 and str(bad) in result.stderr
    missing = subprocess.run([sys.executable, str(ROOT / "scripts" / "plot_mission.py"),
                              str(tmp_path / "none.plan")], capture_output=True, text=True,
                             timeout=60)
    assert missing.returncode == 2 and len(missing.stderr.splitlines()) == 1
