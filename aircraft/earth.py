"""WGS-84 geodetic coordinates to and from a local north-east-down frame about home: the one
local frame of the project, used by the plant (``Plant.state`` north/east) and by the missions
(:mod:`guidance.mission_files`, which re-exports it as :mod:`guidance.geodesy`), so that the
guidance compares positions taken in the same frame.

The local frame is the tangent plane at the home point: geodetic -> ECEF (exact) -> rotated
into north, east, down about home (exact). The only approximation is the use of a plane,
and it shows in the way the guidance reads the frame, as flat ground:

* horizontal: the plane's ``hypot(north, east)`` is ``R sin(s / R)`` for a point at
  geodesic distance ``s``, shorter by ``s**3 / (6 R**2)``: 0.03 mm at 2 km, 4 mm at 10 km,
  3 cm at 20 km (``R`` about 6,371 km; distances measured at home's height, which are
  longer than on the ellipsoid by the factor ``1 + h / R``, 16 ppm at 100 m). The bearing
  is exact to well under 1e-6 rad;
* vertical: a point at the home's ellipsoidal height lies ``s**2 / (2 R)`` below the
  plane, 0.31 m at 2 km. The guidance does not use ``down`` for altitude: a waypoint's
  altitude above home is the difference of heights (or the file's relative altitude).

:mod:`tests.guidance.test_geodesy` checks the horizontal figure against Vincenty's inverse
solution on the ellipsoid, an independent closed form.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

__all__ = ["WGS84_A_M", "WGS84_F", "GRAVITY_MPS2", "LocalFrame", "ecef_to_geodetic",
           "geodetic_to_ecef"]

#: WGS-84 semi-major axis, m.
WGS84_A_M = 6378137.0
#: WGS-84 flattening.
WGS84_F = 1.0 / 298.257223563
_E2 = WGS84_F * (2.0 - WGS84_F)  # first eccentricity squared
#: Standard gravity, m/s^2: every turn rate g tan(phi) / V of the project uses it.
GRAVITY_MPS2 = 9.80665
_B_M = WGS84_A_M * (1.0 - WGS84_F)  # semi-minor axis
_EP2 = _E2 / (1.0 - _E2)  # second eccentricity squared


def geodetic_to_ecef(lat_deg: float, lon_deg: float, height_m: float) -> tuple[float, float, float]:
    """Earth-centred, Earth-fixed coordinates of a geodetic point.

    ``x = (N + h) cos(lat) cos(lon)``, ``y = (N + h) cos(lat) sin(lon)``,
    ``z = (N (1 - e^2) + h) sin(lat)``, with ``N = a / sqrt(1 - e^2 sin^2(lat))``.

    Parameters
    ----------
    lat_deg, lon_deg : float
        Geodetic latitude and longitude, deg.
    height_m : float
        Height above the WGS-84 ellipsoid, m.

    Returns
    -------
    tuple of float
        ``(x, y, z)``, m.
    """
    lat, lon = math.radians(lat_deg), math.radians(lon_deg)
    sin_lat, cos_lat = math.sin(lat), math.cos(lat)
    n = WGS84_A_M / math.sqrt(1.0 - _E2 * sin_lat * sin_lat)
    return ((n + height_m) * cos_lat * math.cos(lon),
            (n + height_m) * cos_lat * math.sin(lon),
            (n * (1.0 - _E2) + height_m) * sin_lat)


def ecef_to_geodetic(x: float, y: float, z: float) -> tuple[float, float, float]:
    """Geodetic latitude, longitude (deg) and height (m) of an ECEF point.

    Bowring's parametric-latitude start refined by Newton-free fixed-point steps; three
    iterations reach 1e-12 rad near the surface (heights from -10 km to 100 km).
    """
    lon = math.atan2(y, x)
    p = math.hypot(x, y)
    # Bowring's initial guess through the parametric latitude
    beta = math.atan2(z * WGS84_A_M, p * _B_M)
    lat = math.atan2(z + _EP2 * _B_M * math.sin(beta) ** 3,
                     p - _E2 * WGS84_A_M * math.cos(beta) ** 3)
    for _ in range(3):
        beta = math.atan2((1.0 - WGS84_F) * math.sin(lat), math.cos(lat))
        lat = math.atan2(z + _EP2 * _B_M * math.sin(beta) ** 3,
                         p - _E2 * WGS84_A_M * math.cos(beta) ** 3)
    sin_lat = math.sin(lat)
    n = WGS84_A_M / math.sqrt(1.0 - _E2 * sin_lat * sin_lat)
    if abs(lat) < math.radians(80.0):
        height = p / math.cos(lat) - n
    else:  # near the poles p / cos(lat) loses precision
        height = z / sin_lat - n * (1.0 - _E2)
    return math.degrees(lat), math.degrees(lon), height


@dataclass(frozen=True)
class LocalFrame:
    """North-east-down tangent-plane frame about a home point.

    Parameters
    ----------
    lat_deg, lon_deg : float
        Home's geodetic latitude and longitude, deg.
    height_m : float
        Home's height, m (ellipsoidal or above mean sea level: the frame only needs
        differences of heights, so use the same datum for home and the points).
    """

    lat_deg: float
    lon_deg: float
    height_m: float = 0.0
    _origin: tuple[float, float, float] = field(init=False, repr=False, compare=False)
    _rotation: tuple[float, ...] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        lat, lon = math.radians(self.lat_deg), math.radians(self.lon_deg)
        sl, cl, so, co = math.sin(lat), math.cos(lat), math.sin(lon), math.cos(lon)
        # rows: north, east, down unit vectors in ECEF
        object.__setattr__(self, "_rotation", (-sl * co, -sl * so, cl,
                                               -so, co, 0.0,
                                               -cl * co, -cl * so, -sl))
        object.__setattr__(self, "_origin",
                           geodetic_to_ecef(self.lat_deg, self.lon_deg, self.height_m))

    def to_ned(self, lat_deg: float, lon_deg: float,
               height_m: float | None = None) -> tuple[float, float, float]:
        """North, east and down of a geodetic point, m.

        Parameters
        ----------
        lat_deg, lon_deg : float
            The point, deg.
        height_m : float, optional
            Its height in the home's datum, m; home's height when omitted.
        """
        x, y, z = geodetic_to_ecef(lat_deg, lon_deg,
                                   self.height_m if height_m is None else height_m)
        x0, y0, z0 = self._origin
        dx, dy, dz = x - x0, y - y0, z - z0
        r = self._rotation
        return (r[0] * dx + r[1] * dy + r[2] * dz,
                r[3] * dx + r[4] * dy + r[5] * dz,
                r[6] * dx + r[7] * dy + r[8] * dz)

    def to_geodetic(self, north_m: float, east_m: float,
                    down_m: float = 0.0) -> tuple[float, float, float]:
        """Geodetic latitude, longitude (deg) and height (m) of a point of the frame."""
        r = self._rotation
        x0, y0, z0 = self._origin
        # the rotation is orthonormal: its transpose is its inverse
        x = x0 + r[0] * north_m + r[3] * east_m + r[6] * down_m
        y = y0 + r[1] * north_m + r[4] * east_m + r[7] * down_m
        z = z0 + r[2] * north_m + r[5] * east_m + r[8] * down_m
        return ecef_to_geodetic(x, y, z)

    def surface_point(self, north_m: float, east_m: float) -> tuple[float, float]:
        """Latitude and longitude (deg) of the point at home's height whose tangent-plane
        north and east are the given ones (the plane point dropped onto the surface)."""
        r = self._rotation
        x0, y0, z0 = self._origin
        # start from the plane point, then move along the local vertical until the height
        # equals home's: two fixed-point steps reach sub-micrometre horizontal agreement
        down = 0.0
        for _ in range(3):
            x = x0 + r[0] * north_m + r[3] * east_m + r[6] * down
            y = y0 + r[1] * north_m + r[4] * east_m + r[7] * down
            z = z0 + r[2] * north_m + r[5] * east_m + r[8] * down
            lat, lon, height = ecef_to_geodetic(x, y, z)
            down += height - self.height_m
        return lat, lon
