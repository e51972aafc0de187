"""Flight patterns, and the paper's three missions built from them.

The paper gives each mission's site, area and waypoint count but not the waypoints; these
generators rebuild them from what it states (see ``campaigns/MISSIONS.md``):

* :func:`nested_squares`: square patterns for the landslide (civil protection);
* :func:`lawnmower`: the grid ("snake") over the paddy field (precision farming);
* :func:`square_spiral`: the polygonal chain winding around the Four Seasons Hotel and
  Tower (urban patrol).

``python scripts/write_missions.py [--out DIR]`` writes ``landslide.plan``, ``paddy.plan``
and ``urban.plan`` (default: the ``campaigns`` folder); the tests check that the shipped files
are what these functions give.
"""

from __future__ import annotations

import math
from itertools import pairwise

from guidance.mission_files import Mission, mission_from_local
from guidance.settings import GuidanceSettings

__all__ = ["HOMES", "MISSION_NAMES", "lawnmower", "nested_squares", "paper_mission",
           "square_spiral"]


def _dms(degrees: int, minutes: int, seconds: float) -> float:
    return degrees + minutes / 60.0 + seconds / 3600.0


#: Home of each mission: the paper's coordinates of the site, deg, and an altitude above
#: mean sea level of 0 m (every waypoint is relative to home; set the real ground height in
#: a ground station if wanted).
HOMES: dict[str, tuple[float, float, float]] = {
    "landslide": (_dms(45, 29, 43.1), _dms(9, 47, 47.3), 0.0),
    "paddy": (_dms(45, 22, 22.2), _dms(8, 17, 34.3), 0.0),
    "urban": (_dms(25, 45, 31.3), -_dms(80, 11, 28.3), 0.0),
}
MISSION_NAMES = tuple(HOMES)


def nested_squares(side_m: float, inset_m: float, count: int) -> list[tuple[float, float]]:
    """Concentric squares about the origin, outermost first, each flown counter-clockwise.

    Square ``k`` has side ``side_m - 2 k inset_m``; it is flown from its south-west corner
    through the south-east, north-east and north-west corners back to the south-west one,
    then a diagonal leg leads to the next square's south-west corner.

    Returns
    -------
    list of (north_m, east_m)
        ``5 * count`` points.
    """
    points = []
    for k in range(count):
        half = side_m / 2.0 - k * inset_m
        if half <= 0:
            raise ValueError(f"square {k} has no area: reduce count or inset_m")
        points += [(-half, -half), (-half, half), (half, half), (half, -half), (-half, -half)]
    return points


def lawnmower(width_m: float, height_m: float, spacing_m: float, band_m: float,
              points_per_line: int = 2) -> list[tuple[float, float]]:
    """A serpentine grid over a ``width_m`` (east) by ``height_m`` (north) field centred on
    the origin.

    Lines run east-west, ``spacing_m`` apart, centred on the field, as many as needed for
    the lines to span the field's height; each extends ``band_m`` beyond the field at both
    ends (the band where the aircraft turns and settles). Alternate lines are flown in
    opposite directions; each line has ``points_per_line`` evenly spaced waypoints.

    Returns
    -------
    list of (north_m, east_m)
    """
    lines = math.ceil(height_m / spacing_m) + 1
    south = -(lines - 1) * spacing_m / 2.0
    west, east = -width_m / 2.0 - band_m, width_m / 2.0 + band_m
    stations = [west + (east - west) * i / (points_per_line - 1) for i in range(points_per_line)]
    points = []
    for line in range(lines):
        north = south + line * spacing_m
        row = stations if line % 2 == 0 else stations[::-1]
        points += [(north, x) for x in row]
    return points


def square_spiral(inner_half_m: float, growth_m: float, count: int) -> list[tuple[float, float]]:
    """An outward square spiral about the origin, counter-clockwise from the south-west.

    Corner ``k`` lies on the diagonal of a square of half-side ``inner_half_m + k growth_m``
    (corners cycle south-west, south-east, north-east, north-west), so consecutive rings
    are ``4 growth_m`` apart and no leg passes closer to the origin than ``inner_half_m``
    minus a fraction of ``growth_m``.

    Returns
    -------
    list of (north_m, east_m)
        ``count`` corners.
    """
    corners = ((-1.0, -1.0), (-1.0, 1.0), (1.0, 1.0), (1.0, -1.0))
    return [(corners[k % 4][0] * (inner_half_m + k * growth_m),
             corners[k % 4][1] * (inner_half_m + k * growth_m)) for k in range(count)]


def _spiral_length(inner_half_m: float, growth_m: float, count: int) -> float:
    points = square_spiral(inner_half_m, growth_m, count)
    return math.fsum(math.dist(a, b) for a, b in pairwise(points))


#: Side of the landslide's outer square: 180 ha = 1,341.6 m squared, m.
LANDSLIDE_SIDE_M = math.sqrt(180e4)
#: Inset between nested landslide squares, m: 150 m rings, about the swath of a camera of
#: 74 deg field of view at 100 m.
LANDSLIDE_INSET_M = 150.0
LANDSLIDE_SQUARES = 4
#: Urban patrol: 36 corners, inner ring 150 m from the tower, length for 2180 s at 13.5 m/s.
URBAN_WAYPOINTS = 36
URBAN_INNER_HALF_M = 150.0
URBAN_FLIGHT_TIME_S = 2180.0


def _urban_growth_m(airspeed_mps: float) -> float:
    """Growth per corner giving the spiral a length of ``2180 s * airspeed`` (bisection)."""
    target = URBAN_FLIGHT_TIME_S * airspeed_mps
    low, high = 0.0, 200.0
    for _ in range(60):
        middle = (low + high) / 2.0
        if _spiral_length(URBAN_INNER_HALF_M, middle, URBAN_WAYPOINTS) < target:
            low = middle
        else:
            high = middle
    return round((low + high) / 2.0, 3)


def paper_mission(name: str, settings: GuidanceSettings | None = None) -> Mission:
    """One of the paper's missions, ``landslide``, ``paddy`` or ``urban``, in memory.

    All waypoints at ``settings.altitude_m`` (100 m) above home.
    """
    settings = settings if settings is not None else GuidanceSettings()
    if name == "landslide":
        points = nested_squares(LANDSLIDE_SIDE_M, LANDSLIDE_INSET_M, LANDSLIDE_SQUARES)
    elif name == "paddy":
        # 200 x 150 m field, 20 m lines, 10 m turn band; 9 lines x 3 waypoints = 27
        points = lawnmower(200.0, 150.0, 20.0, 10.0, points_per_line=3)
    elif name == "urban":
        points = square_spiral(URBAN_INNER_HALF_M, _urban_growth_m(settings.airspeed_mps),
                               URBAN_WAYPOINTS)
    else:
        raise ValueError(f"unknown mission {name!r}: expected one of {', '.join(HOMES)}")
    altitude = settings.altitude_m
    return mission_from_local(HOMES[name], [(n, e, altitude) for n, e in points],
                              source=name, cruise_speed_mps=settings.airspeed_mps,
                              min_leg_m=settings.proximity_radius_m)
