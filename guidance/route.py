"""The route of a mission: its waypoints as points of the local frame and the legs between.

Leg ``i`` runs from waypoint ``i`` to waypoint ``i + 1``; a looping mission has a closing
leg from the last waypoint back to the first. Every mission guidance
(:class:`guidance.waypoints.WaypointGuidance`,
:class:`guidance.path_following.PathFollowingGuidance`) flies a :class:`Route` and refuses
the same missions: fewer than two waypoints, or a leg shorter than the proximity radius
(its end would lie inside its start's circle, both reached at once).

A short leg (:meth:`Route.is_short`) cannot be flown as a line by the paper's guidance:
the turns at its two corners, of ``dpsi_in`` and ``dpsi_out``, do not both fit on it, each
an arc of radius ``R`` tangent to both legs taking ``R tan(|dpsi| / 2)`` of it, with a turn
diameter as the most any leg needs:

    L < R min(2, tan(|dpsi_in| / 2) + tan(|dpsi_out| / 2)).

Its sharper corners are turned at the circle where a lead turn does not fit. The paddy
field's 20 m cross legs, between two 90 deg corners, are such legs (less than ``2 R``,
77 m). Its 110 m half lines are not, whatever the airspeed: the waypoint in the middle of
a line is no corner, and the reversal at the line's end needs ``R`` of it. (A rule on
length alone, ``L < 2 R``, made them short in the campaign's fast runs, where ``R`` passes
55 m: the guidance then turned off the line at its middle waypoint, reached waypoints as
"passed" 50 to 100 m from them, and flew loops across the field.)
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from itertools import pairwise

from guidance.angles import wrap_pi
from guidance.cross_track import Leg
from guidance.references import Phase
from guidance.settings import LEG_TOLERANCE_M

__all__ = ["Route", "OnRoute", "points_of"]

#: A corner's turn is counted at most this in the short-leg test, rad (so ``tan`` of its
#: half stays finite; the test bounds the sum by a turn diameter anyway).
_MAX_CORNER_RAD = math.radians(179.0)


def points_of(mission) -> list[tuple[float, float, float]]:
    """``(north, east, altitude)`` of each waypoint of a mission or a sequence of points.

    Parameters
    ----------
    mission : Mission or sequence of (north_m, east_m, altitude_m)
        A :class:`guidance.mission_files.Mission` (its ``waypoints``), waypoints with
        ``north_m``, ``east_m``, ``altitude_m``, or triples, m.
    """
    waypoints = getattr(mission, "waypoints", mission)
    points = []
    for point in waypoints:
        if hasattr(point, "north_m"):
            points.append((float(point.north_m), float(point.east_m), float(point.altitude_m)))
        else:
            north, east, altitude = point
            points.append((float(north), float(east), float(altitude)))
    return points


@dataclass(frozen=True, slots=True)
class Route:
    """A mission's points and legs.

    Attributes
    ----------
    points : tuple of (float, float, float)
        ``(north_m, east_m, altitude_m)`` of each waypoint, m.
    legs : tuple of Leg
        ``legs[i]`` from waypoint ``pairs[i][0]`` to ``pairs[i][1]``: ``i`` to ``i + 1``,
        and the last to 0 for the closing leg of a loop.
    pairs : tuple of (int, int)
        The waypoint indices at each leg's ends.
    loop : bool
        After the last waypoint the mission goes on to the first.
    """

    points: tuple[tuple[float, float, float], ...]
    legs: tuple[Leg, ...]
    pairs: tuple[tuple[int, int], ...]
    loop: bool

    @classmethod
    def of(cls, mission, proximity_radius_m: float, *, loop: bool = False) -> Route:
        """The route of ``mission`` (see :func:`points_of`).

        Raises
        ------
        ValueError
            Fewer than two waypoints, or a leg shorter than ``proximity_radius_m``
            (including the closing leg when looping).
        """
        points = points_of(mission)
        if len(points) < 2:
            raise ValueError(f"a mission needs at least 2 waypoints, got {len(points)}")
        pairs = list(pairwise(range(len(points))))
        if loop:
            pairs.append((len(points) - 1, 0))
        _check_lengths(points, pairs, proximity_radius_m)
        legs = tuple(Leg(points[i][0], points[i][1], points[j][0], points[j][1])
                     for i, j in pairs)
        return cls(tuple(points), legs, tuple(pairs), loop)

    def check_legs(self, proximity_radius_m: float) -> None:
        """Raise ValueError if a leg is shorter than ``proximity_radius_m``."""
        _check_lengths(self.points, self.pairs, proximity_radius_m)

    def next_leg(self, index: int) -> int | None:
        """Index of the leg after leg ``index``, None at the end of an open mission."""
        if index + 1 < len(self.legs):
            return index + 1
        return 0 if self.loop else None

    def is_short(self, index: int, course_in_rad: float, turn_radius_m: float) -> bool:
        """Whether leg ``index``, entered on the course ``course_in_rad``, is too short to be
        flown as a line with turns of radius ``turn_radius_m`` (module docstring).

        Two 90 deg corners need a turn diameter, as do sharper ones (turned at the circle
        where a lead turn does not fit); a corner with no turn needs nothing, so a waypoint
        on a straight line does not make the legs beside it short."""
        following = self.next_leg(index)
        if following is None:
            return False
        leg = self.legs[index]
        need = sum(math.tan(0.5 * min(abs(wrap_pi(turn)), _MAX_CORNER_RAD)) for turn in (
            leg.course_rad - course_in_rad, self.legs[following].course_rad - leg.course_rad))
        return leg.length_m < turn_radius_m * min(2.0, need)


def _check_lengths(points, pairs, proximity_radius_m: float) -> None:
    """Raise ValueError at the first leg of ``pairs`` shorter than the proximity radius."""
    for i, j in pairs:
        length = math.hypot(points[j][0] - points[i][0], points[j][1] - points[i][1])
        if length < proximity_radius_m - LEG_TOLERANCE_M:
            raise ValueError(
                f"leg from waypoint {i} to waypoint {j} is {length:.1f} m, shorter than "
                f"the {proximity_radius_m} m proximity radius")


class OnRoute:
    """The route's points, legs and loop flag, read through a guidance's ``route``
    attribute (a :class:`Route`), and where the guidance is on it (its ``_target`` waypoint
    and ``_phase``): shared by the waypoint guidance and the path follower."""

    route: Route
    _target: int
    _phase: Phase

    @property
    def target(self) -> int:
        """Index of the waypoint flown to (the last one once the mission is done)."""
        return self._target

    @property
    def phase(self) -> Phase:
        """Current phase."""
        return self._phase

    @property
    def done(self) -> bool:
        """True once the last waypoint has been reached (never when looping)."""
        return self._phase is Phase.DONE

    @property
    def points(self) -> tuple[tuple[float, float, float], ...]:
        """``(north_m, east_m, altitude_m)`` of each waypoint."""
        return self.route.points

    @property
    def legs(self) -> tuple[Leg, ...]:
        """legs[i] runs from waypoint i to waypoint i + 1 (to 0 for the closing leg)."""
        return self.route.legs

    @property
    def loop(self) -> bool:
        """After the last waypoint the mission starts again."""
        return self.route.loop
