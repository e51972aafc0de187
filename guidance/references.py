"""What the guidance reads and gives every period: the navigation state in, the references
``u_ref``, ``h_ref``, ``psi_ref`` out (with the leg, the target, the cross-track error and
the phase), and the record of a waypoint reached.

Every mission guidance (:class:`guidance.waypoints.WaypointGuidance`,
:class:`guidance.path_following.PathFollowingGuidance`) and the loiter
(:mod:`guidance.loiter`) speak these records; :class:`Phase`'s integer is the code the
flight logs write.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum
from typing import NamedTuple

__all__ = ["GuidanceReference", "NavState", "Phase", "ReachEvent"]


class Phase(IntEnum):
    """Guidance phase; the integer is the code written to flight logs."""

    APPROACH = 0
    TURN = 1
    STRAIGHT = 2
    DONE = 3
    #: circling a point (:mod:`guidance.loiter`), not part of a mission
    LOITER = 4

    @property
    def label(self) -> str:
        """Lower-case name, e.g. ``"straight"``."""
        return self.name.lower()


class NavState(NamedTuple):
    """The navigation state the guidance reads, in the local frame about home (a named
    tuple, as the references below: built every guidance period, 0.3 us against a frozen
    dataclass's 0.8 us).

    Attributes
    ----------
    north_m, east_m : float
        Position, m.
    altitude_m : float
        Height above home, m.
    v_north_mps, v_east_mps : float
        Ground velocity, m/s.
    heading_rad : float
        Heading (yaw) angle, rad clockwise from north.
    airspeed_mps : float or None
        True airspeed, m/s, for the wind estimate; the airspeed reference when None.
    """

    north_m: float
    east_m: float
    altitude_m: float
    v_north_mps: float
    v_east_mps: float
    heading_rad: float
    airspeed_mps: float | None = None


class GuidanceReference(NamedTuple):
    """What the guidance gives every period.

    Attributes
    ----------
    u_ref_mps : float
        Airspeed reference, m/s.
    h_ref_m : float
        Altitude reference above home, m.
    psi_ref_rad : float
        Heading reference, rad in ``[-pi, pi)``.
    turn_rate_ref_radps : float
        Turn rate of the heading reference, rad/s (the heading loop's bank feedforward).
    leg : int
        The leg whose line is flown, ``i`` from waypoint ``i`` to ``i + 1`` (to 0 for the
        closing leg of a loop); -1 on the approach. Usually the leg ending at ``target``;
        while ``target`` ends a short leg (module docstring), the leg after it.
    target : int
        Index of the waypoint flown to (the last one once the mission is done).
    cross_track_m : float
        Signed cross-track error from the line of ``leg``, m, positive right of it.
    phase : Phase
        Guidance phase.
    """

    u_ref_mps: float
    h_ref_m: float
    psi_ref_rad: float
    turn_rate_ref_radps: float
    leg: int
    target: int
    cross_track_m: float
    phase: Phase

    @property
    def done(self) -> bool:
        """The mission is over (last waypoint reached, no loop)."""
        return self.phase is Phase.DONE


@dataclass(frozen=True, slots=True)
class ReachEvent:
    """A waypoint reached.

    Attributes
    ----------
    waypoint : int
        Its index.
    lap : int
        0 for the first pass; counts passes through the mission when looping.
    time_s : float
        Guidance time when it was reached (updates times the period), s.
    distance_m : float
        Distance from the aircraft to the waypoint then, m.
    passed : bool
        True when reached by crossing the finish line outside the proximity circle.
    """

    waypoint: int
    lap: int
    time_s: float
    distance_m: float
    passed: bool
