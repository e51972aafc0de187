"""Paths for the path-following laws: a straight line and a circle, in the local frame.

Both laws of this package (:mod:`guidance.path_following.l1`,
:mod:`guidance.path_following.npfg`) see a path through the same few quantities at the
aircraft's position ``p = (N, E)``:

* the signed track error ``e``, positive right of the path seen along it (the sign of
  :meth:`guidance.cross_track.Leg.cross_track_m`);
* the unit tangent ``t`` at the closest point, in the direction of travel;
* the signed curvature ``kappa``, positive where the path turns right (clockwise seen from
  above), 0 on a line;
* for L1, the reference point: where the circle of radius ``L1`` about the aircraft cuts
  the path ahead (Park, Deyst & How 2004).

Circle of centre ``c``, radius ``R``, direction ``s`` (+1 clockwise, -1 anticlockwise),
with ``r = |p - c|`` and ``u = (p - c) / r``:

    t = s (-u_E, u_N),   e = -s (r - R),   kappa = s / R,

the curvature of the concentric circle through ``p`` being ``s / r = kappa / (1 - kappa e)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from guidance.cross_track import Leg

__all__ = ["CirclePath", "LinePath", "PathPoint"]


@dataclass(frozen=True, slots=True)
class PathPoint:
    """What a law reads from a path at the aircraft's position.

    Attributes
    ----------
    track_error_m : float
        Signed distance from the path, m, positive right of it.
    tangent_north, tangent_east : float
        Unit tangent at the closest point, in the direction of travel.
    curvature_1pm : float
        Signed curvature of the path there, 1/m, positive turning right.
    """

    track_error_m: float
    tangent_north: float
    tangent_east: float
    curvature_1pm: float


class LinePath:
    """The infinite line through a leg, flown in the leg's direction.

    Parameters
    ----------
    leg : Leg
        The leg; its line extends beyond both ends.
    """

    __slots__ = ("leg",)

    def __init__(self, leg: Leg) -> None:
        self.leg = leg

    def point(self, north_m: float, east_m: float) -> PathPoint:
        """Track error, tangent and curvature (0) at ``(north_m, east_m)``."""
        leg = self.leg
        return PathPoint(leg.cross_track_m(north_m, east_m), leg.unit_north, leg.unit_east,
                         0.0)

    def l1_point(self, north_m: float, east_m: float, l1_m: float,
                 max_intercept_rad: float) -> tuple[float, float]:
        """The L1 reference point ``(north, east)``: on the line, ``L1`` from the aircraft,
        ahead of the foot of the perpendicular.

        With the track error ``e`` the point lies ``sqrt(L1**2 - e**2)`` ahead of the foot, so
        the line of sight meets the line at ``asin(|e| / L1)``. That intercept is capped at
        ``max_intercept_rad`` (as ArduPlane caps it at 45 deg): where ``|e| > L1 sin(cap)``,
        and always when ``|e| >= L1`` (the circle misses the line), the point is
        ``|e| / tan(cap)`` ahead of the foot instead.
        """
        leg = self.leg
        e = leg.cross_track_m(north_m, east_m)
        along = leg.along_track_m(north_m, east_m)
        if abs(e) <= l1_m * math.sin(max_intercept_rad):
            lead = math.sqrt(l1_m * l1_m - e * e)
        else:
            lead = abs(e) / math.tan(max_intercept_rad)
        s = along + lead
        return (leg.start_north_m + s * leg.unit_north, leg.start_east_m + s * leg.unit_east)


class CirclePath:
    """A circle flown clockwise (``direction = +1``) or anticlockwise (-1).

    Parameters
    ----------
    center_north_m, center_east_m : float
        Centre, m.
    radius_m : float
        Radius, m (> 0).
    direction : int
        +1 clockwise (right turns), -1 anticlockwise.
    """

    __slots__ = ("center_north_m", "center_east_m", "radius_m", "direction")

    def __init__(self, center_north_m: float, center_east_m: float, radius_m: float,
                 direction: int = 1) -> None:
        if not radius_m > 0.0:
            raise ValueError(f"a circle needs a radius > 0, got {radius_m!r}")
        if direction not in (1, -1):
            raise ValueError(f"direction: expected +1 or -1, got {direction!r}")
        self.center_north_m, self.center_east_m = float(center_north_m), float(center_east_m)
        self.radius_m = float(radius_m)
        self.direction = direction

    def _radial(self, north_m: float, east_m: float) -> tuple[float, float, float]:
        d_north, d_east = north_m - self.center_north_m, east_m - self.center_east_m
        r = math.hypot(d_north, d_east)
        if r == 0.0:  # at the centre every direction is as good: take north
            return 0.0, 1.0, 0.0
        return r, d_north / r, d_east / r

    def point(self, north_m: float, east_m: float) -> PathPoint:
        """Track error, tangent and curvature at ``(north_m, east_m)`` (module docstring)."""
        r, u_north, u_east = self._radial(north_m, east_m)
        s = self.direction
        return PathPoint(-s * (r - self.radius_m), -s * u_east, s * u_north,
                         s / self.radius_m)

    def l1_point(self, north_m: float, east_m: float, l1_m: float,
                 max_intercept_rad: float) -> tuple[float, float]:
        """The L1 reference point: where the circle of radius ``L1`` about the aircraft cuts
        this circle, the cut ahead in the direction of travel; the closest point of the
        circle when they do not cut (``|r - R| > L1`` or ``r + R < L1``).

        ``max_intercept_rad`` is unused on a circle (the cap is for lines far off track).
        """
        r, u_north, u_east = self._radial(north_m, east_m)
        big_r = self.radius_m
        cn, ce = self.center_north_m, self.center_east_m
        if r == 0.0 or not abs(r - big_r) <= l1_m <= r + big_r:
            return cn + big_r * u_north, ce + big_r * u_east
        # the cut at angle +-gamma from the centre's line to the aircraft (law of cosines)
        cos_gamma = (r * r + big_r * big_r - l1_m * l1_m) / (2.0 * r * big_r)
        gamma = math.acos(max(-1.0, min(1.0, cos_gamma)))
        # ahead: rotated from u by gamma in the direction of travel (clockwise for s = +1)
        angle = math.atan2(u_east, u_north) + self.direction * gamma
        return cn + big_r * math.cos(angle), ce + big_r * math.sin(angle)
