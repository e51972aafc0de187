"""WGS-84 local tangent plane about an origin: geodetic latitude/longitude <-> north/east.

.. math::

    N = (\\varphi - \\varphi_0)\\, R_M(\\varphi_0), \\qquad
    E = (\\lambda - \\lambda_0)\\, R_N(\\varphi_0) \\cos\\varphi_0,

    R_M = \\frac{a (1 - e^2)}{(1 - e^2 \\sin^2\\varphi_0)^{3/2}}, \\qquad
    R_N = \\frac{a}{\\sqrt{1 - e^2 \\sin^2\\varphi_0}} .

The flat-earth error grows with the square of the distance: below 1 m at 3 km from
the origin for these latitudes, well below GPS error, across the missions flown here.
"""

from __future__ import annotations

import math

__all__ = ["WGS84_A_M", "WGS84_E2", "LocalTangentPlane"]

WGS84_A_M = 6378137.0
WGS84_F = 1.0 / 298.257223563
WGS84_E2 = WGS84_F * (2.0 - WGS84_F)


class LocalTangentPlane:
    """North/east [m] about ``(origin_lat_deg, origin_lon_deg)``, and back."""

    __slots__ = ("origin_lat_deg", "origin_lon_deg", "_m_per_deg_north", "_m_per_deg_east")

    def __init__(self, origin_lat_deg: float, origin_lon_deg: float) -> None:
        if not (-90.0 < origin_lat_deg < 90.0) or not (-180.0 <= origin_lon_deg <= 180.0):
            raise ValueError(f"origin out of range: {origin_lat_deg}, {origin_lon_deg}")
        self.origin_lat_deg = origin_lat_deg
        self.origin_lon_deg = origin_lon_deg
        lat0 = math.radians(origin_lat_deg)
        w = 1.0 - WGS84_E2 * math.sin(lat0) ** 2
        meridian_m = WGS84_A_M * (1.0 - WGS84_E2) / w**1.5
        prime_vertical_m = WGS84_A_M / math.sqrt(w)
        self._m_per_deg_north = math.radians(1.0) * meridian_m
        self._m_per_deg_east = math.radians(1.0) * prime_vertical_m * math.cos(lat0)

    def to_local(self, lat_deg: float, lon_deg: float) -> tuple[float, float]:
        """(north_m, east_m) of a geodetic point."""
        return ((lat_deg - self.origin_lat_deg) * self._m_per_deg_north,
                (lon_deg - self.origin_lon_deg) * self._m_per_deg_east)

    def to_geodetic(self, north_m: float, east_m: float) -> tuple[float, float]:
        """(lat_deg, lon_deg) of a local point."""
        return (self.origin_lat_deg + north_m / self._m_per_deg_north,
                self.origin_lon_deg + east_m / self._m_per_deg_east)
