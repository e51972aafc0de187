"""The one local frame: the plant reports its north/east in the missions' own frame."""

import math

import pytest

from aircraft.earth import LocalFrame, ecef_to_geodetic, geodetic_to_ecef
from aircraft.plant import Plant, PlantSettings

HOME = (45.07, 7.68, 240.0)  # Turin-ish, home height 240 m


@pytest.mark.parametrize("north_m, east_m", [(20_000.0, 0.0), (0.0, -20_000.0),
                                             (14_142.1, 14_142.1)])
def test_plant_north_east_at_a_waypoint_20_km_away_match_the_missions(north_m, east_m):
    """A waypoint 20 km from home, put in the frame as the mission files do (its point at
    home's height), and the plant started there: the plant's north/east are the
    waypoint's to 0.1 m (the flat-earth plane they used to differ by 35.8 m at 20 km)."""
    frame = LocalFrame(*HOME)
    lat, lon = frame.surface_point(north_m, east_m)
    n_wp, e_wp, _ = frame.to_ned(lat, lon)
    assert math.hypot(n_wp - north_m, e_wp - east_m) < 1e-3
    plant = Plant(PlantSettings(latitude_deg=lat, longitude_deg=lon, altitude_m=100.0,
                                origin_latitude_deg=HOME[0], origin_longitude_deg=HOME[1],
                                origin_height_m=HOME[2]))
    s = plant.state
    assert math.hypot(s.north_m - n_wp, s.east_m - e_wp) < 0.1


def test_the_frame_round_trips_and_is_shared_with_the_missions():
    import guidance.geodesy as geodesy

    assert geodesy.LocalFrame is LocalFrame          # one class, one home
    frame = LocalFrame(*HOME)
    lat, lon, h = frame.to_geodetic(1234.5, -678.9, -50.0)
    n, e, d = frame.to_ned(lat, lon, h)
    assert (n, e, d) == pytest.approx((1234.5, -678.9, -50.0), abs=1e-6)
    x, y, z = geodetic_to_ecef(*HOME)
    assert ecef_to_geodetic(x, y, z) == pytest.approx(HOME, abs=1e-9)


def test_bad_origin_height_is_refused():
    with pytest.raises(ValueError, match="origin_height_m"):
        PlantSettings(origin_height_m=math.nan)
