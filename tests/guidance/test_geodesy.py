"""Local tangent-plane frame against an independent oracle: Vincenty's inverse on WGS-84."""

import math

import pytest

from guidance.geodesy import LocalFrame, ecef_to_geodetic, geodetic_to_ecef

A, F = 6378137.0, 1.0 / 298.257223563
B = A * (1.0 - F)
#: the paper's three sites, and two more far from them (equator, high latitude)
SITES = [(45.495306, 9.796472), (45.372833, 8.292861), (25.758694, -80.191194),
         (0.0, 0.0), (-68.5, 77.9)]


def vincenty_inverse(lat1, lon1, lat2, lon2):
    """Geodesic distance (m) and initial azimuth (rad) on the WGS-84 ellipsoid (Vincenty
    1975, iterated on lambda); written here from the paper, independent of the module."""
    u1 = math.atan((1 - F) * math.tan(math.radians(lat1)))
    u2 = math.atan((1 - F) * math.tan(math.radians(lat2)))
    big_l = math.radians(lon2 - lon1)
    lam = big_l
    for _ in range(200):
        sin_lam, cos_lam = math.sin(lam), math.cos(lam)
        sin_sigma = math.hypot(math.cos(u2) * sin_lam,
                               math.cos(u1) * math.sin(u2) - math.sin(u1) * math.cos(u2) * cos_lam)
        cos_sigma = math.sin(u1) * math.sin(u2) + math.cos(u1) * math.cos(u2) * cos_lam
        sigma = math.atan2(sin_sigma, cos_sigma)
        sin_alpha = math.cos(u1) * math.cos(u2) * sin_lam / sin_sigma
        cos2_alpha = 1 - sin_alpha ** 2
        cos_2sm = cos_sigma - 2 * math.sin(u1) * math.sin(u2) / cos2_alpha if cos2_alpha else 0.0
        c = F / 16 * cos2_alpha * (4 + F * (4 - 3 * cos2_alpha))
        previous = lam
        lam = big_l + (1 - c) * F * sin_alpha * (
            sigma + c * sin_sigma * (cos_2sm + c * cos_sigma * (-1 + 2 * cos_2sm ** 2)))
        if abs(lam - previous) < 1e-13:
            break
    u_sq = cos2_alpha * (A ** 2 - B ** 2) / B ** 2
    big_a = 1 + u_sq / 16384 * (4096 + u_sq * (-768 + u_sq * (320 - 175 * u_sq)))
    big_b = u_sq / 1024 * (256 + u_sq * (-128 + u_sq * (74 - 47 * u_sq)))
    delta = big_b * sin_sigma * (cos_2sm + big_b / 4 * (
        cos_sigma * (-1 + 2 * cos_2sm ** 2)
        - big_b / 6 * cos_2sm * (-3 + 4 * sin_sigma ** 2) * (-3 + 4 * cos_2sm ** 2)))
    distance = B * big_a * (sigma - delta)
    azimuth = math.atan2(math.cos(u2) * math.sin(lam),
                         math.cos(u1) * math.sin(u2) - math.sin(u1) * math.cos(u2) * math.cos(lam))
    return distance, azimuth


@pytest.mark.parametrize("site", SITES)
@pytest.mark.parametrize("bearing_deg", [0, 45, 90, 135, 180, 225, 270, 315, 17, 263])
def test_tangent_plane_at_2km_matches_the_geodesic(site, bearing_deg):
    """At 2 km the plane's horizontal distance is the geodesic's to 1 mm (the module states
    s**3 / (6 R**2) = 0.03 mm) and its bearing the geodesic's azimuth to 1e-6 rad."""
    frame = LocalFrame(*site, 0.0)  # on the ellipsoid, where Vincenty measures
    bearing = math.radians(bearing_deg)
    lat, lon = frame.surface_point(2000.0 * math.cos(bearing), 2000.0 * math.sin(bearing))
    north, east, _ = frame.to_ned(lat, lon)
    distance, azimuth = vincenty_inverse(site[0], site[1], lat, lon)
    assert abs(math.hypot(north, east) - distance) < 1e-3
    assert abs(math.remainder(math.atan2(east, north) - azimuth, 2 * math.pi)) < 1e-6
    # and the stated figure: shorter than the geodesic by about s^3 / (6 R^2)
    assert distance - math.hypot(north, east) == pytest.approx(2000.0 ** 3 / (6 * 6.371e6 ** 2),
                                                               abs=2e-5)


def test_tangent_plane_error_at_20km_is_the_stated_3cm():
    frame = LocalFrame(45.0, 9.0)
    lat, lon = frame.surface_point(20_000.0, 0.0)
    distance, _ = vincenty_inverse(45.0, 9.0, lat, lon)
    assert 0.02 < distance - 20_000.0 < 0.04


def test_the_surface_drops_below_the_plane_by_s2_over_2r():
    frame = LocalFrame(45.0, 9.0, 0.0)
    lat, lon = frame.surface_point(2000.0, 0.0)
    down = frame.to_ned(lat, lon, 0.0)[2]
    assert down == pytest.approx(2000.0 ** 2 / (2 * 6.38e6), rel=0.01)  # 0.31 m


@pytest.mark.parametrize("site", SITES)
def test_round_trip_geodetic_ned_geodetic(site):
    frame = LocalFrame(*site, 230.0)
    for north, east, down in [(0, 0, 0), (1500.0, -730.0, -100.0), (-2000.0, 2000.0, 50.0)]:
        lat, lon, height = frame.to_geodetic(north, east, down)
        back = frame.to_ned(lat, lon, height)
        assert back == pytest.approx((north, east, down), abs=1e-6)


@pytest.mark.parametrize("lat", [-89.9, -60.0, -1.0, 0.0, 33.3, 45.5, 85.0, 90.0])
@pytest.mark.parametrize("height", [-100.0, 0.0, 1000.0, 30_000.0])
def test_ecef_round_trip(lat, height):
    x, y, z = geodetic_to_ecef(lat, 12.5, height)
    lat2, lon2, height2 = ecef_to_geodetic(x, y, z)
    assert lat2 == pytest.approx(lat, abs=1e-9)
    assert height2 == pytest.approx(height, abs=1e-4)
    if abs(lat) < 90.0:
        assert lon2 == pytest.approx(12.5, abs=1e-9)


def test_ecef_of_known_points():
    assert geodetic_to_ecef(0.0, 0.0, 0.0) == pytest.approx((A, 0.0, 0.0))
    assert geodetic_to_ecef(90.0, 0.0, 0.0) == pytest.approx((0.0, 0.0, B), abs=1e-6)
    assert geodetic_to_ecef(0.0, 90.0, 10.0) == pytest.approx((0.0, A + 10.0, 0.0), abs=1e-6)


def test_axes_point_north_and_east():
    frame = LocalFrame(45.0, 9.0)
    north = frame.to_ned(45.001, 9.0)
    east = frame.to_ned(45.0, 9.001)
    assert north[0] > 100 and abs(north[1]) < 1e-6
    assert east[1] > 70 and abs(east[0]) < 0.01
