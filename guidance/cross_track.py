"""Cross-track and along-track distance to a leg, by a cross product.

The paper writes the cross-track error (CTE) of the aircraft ``(N, E)`` on the leg from
``WP_n = (N_n, E_n)`` to ``WP_n+1`` as

    eps_r = |E - m N - (E_n - m N_n)| / sqrt(m**2 + 1),   m = (E_n+1 - E_n) / (N_n+1 - N_n),

which divides by zero on an east-west leg. The same distance, signed, is the 2D cross
product of the leg's unit vector ``t = (dN, dE) / L`` with the aircraft's offset
``r = (N - N_n, E - E_n)``:

    CTE = t_N r_E - t_E r_N,

valid for every leg direction. Positive means right of the leg, seen along it (east of a
northbound leg). Multiplying the paper's numerator by ``N_n+1 - N_n`` shows
``|CTE| = eps_r`` wherever the paper's form is defined. The along-track distance is the dot
product ``t . r``.
"""

from __future__ import annotations

import math

__all__ = ["Leg", "cross_track_error"]


class Leg:
    """A straight leg between two points of the local frame, with its unit vector cached.

    Parameters
    ----------
    start_north_m, start_east_m, end_north_m, end_east_m : float
        The leg's end points, m. They must differ.
    """

    __slots__ = ("start_north_m", "start_east_m", "end_north_m", "end_east_m", "length_m",
                 "unit_north", "unit_east", "course_rad")

    def __init__(self, start_north_m: float, start_east_m: float,
                 end_north_m: float, end_east_m: float) -> None:
        d_north, d_east = end_north_m - start_north_m, end_east_m - start_east_m
        length = math.hypot(d_north, d_east)
        if not length > 0.0:
            raise ValueError("a leg needs two distinct end points")
        self.start_north_m, self.start_east_m = float(start_north_m), float(start_east_m)
        self.end_north_m, self.end_east_m = float(end_north_m), float(end_east_m)
        self.length_m = length
        self.unit_north, self.unit_east = d_north / length, d_east / length
        #: course of the leg, rad clockwise from north, in [-pi, pi]
        self.course_rad = math.atan2(d_east, d_north)

    def cross_track_m(self, north_m: float, east_m: float) -> float:
        """Signed distance from the leg's line, m; positive right of the leg."""
        return (self.unit_north * (east_m - self.start_east_m)
                - self.unit_east * (north_m - self.start_north_m))

    def along_track_m(self, north_m: float, east_m: float) -> float:
        """Distance from the start along the leg to the point's projection, m."""
        return (self.unit_north * (north_m - self.start_north_m)
                + self.unit_east * (east_m - self.start_east_m))

    def __repr__(self) -> str:
        return (f"Leg(({self.start_north_m:.1f}, {self.start_east_m:.1f}) -> "
                f"({self.end_north_m:.1f}, {self.end_east_m:.1f}))")


def cross_track_error(north_m: float, east_m: float, start: tuple[float, float],
                      end: tuple[float, float]) -> float:
    """Signed cross-track error of ``(north_m, east_m)`` on the leg ``start -> end``, m.

    ``start`` and ``end`` are ``(north, east)`` pairs, m. Positive right of the leg.
    """
    return Leg(start[0], start[1], end[0], end[1]).cross_track_m(north_m, east_m)
