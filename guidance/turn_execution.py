"""Flying a planned turn: its sweeps fed to the smoother, and the path it lays out.

:class:`TurnExecution` gives the smoother a plan's heading sweeps
(:class:`guidance.turns.TurnPlan`) one after the other as forced-direction turns, so the
flown reference is the predicted one, and says when the first of two turns is due for its
revision (:func:`guidance.turns.revise_turn`). :class:`PathOffset` follows where the
aircraft is from where the references given would have taken it (the lead turns' landing,
:mod:`guidance.lead_turns`).
"""

from __future__ import annotations

import math

from guidance.angles import wrap_pi
from guidance.turns import DONE_RAD, TurnPlan

__all__ = ["REVISE_RAD", "PathOffset", "TurnExecution"]

#: A two-turn plan is planned again this far before the end of its first turn, rad.
REVISE_RAD = math.radians(30.0)


class TurnExecution:
    """Feeds a plan's sweeps to the smoother, one forced-direction turn after the other.

    Parameters
    ----------
    plan : TurnPlan
        The plan.
    heading_rad : float
        The smoother's heading now.
    revised : bool, optional
        The plan is already a revision (see :attr:`due_for_revision`).
    lead : bool, optional
        The plan is a lead turn, started before its waypoint is reached.
    """

    __slots__ = ("plan", "revised", "lead", "_index", "_swept", "_last")

    def __init__(self, plan: TurnPlan, heading_rad: float, revised: bool = False,
                 lead: bool = False) -> None:
        self.plan = plan
        self.revised = revised
        self.lead = lead
        self._index = 0
        self._swept = 0.0
        self._last = heading_rad

    @property
    def due_for_revision(self) -> bool:
        """A two-turn plan not yet revised, near the end of its first turn: the aircraft's
        lag behind the reference during the roll-in has moved it off the prediction, and a
        new plan from here corrects where the second turn starts."""
        if self.revised or len(self.plan.sweeps) < 2 or self._index != 0:
            return False
        return self.plan.sweeps[0][1] - self._swept < REVISE_RAD

    @property
    def first_turn_left(self) -> tuple[int, float]:
        """Direction and angle still to turn in the first sweep."""
        direction, angle = self.plan.sweeps[0]
        return direction, angle - self._swept

    def to_go(self, heading_rad: float) -> float | None:
        """Signed angle the reference still has to turn (for the smoother), or None when
        the plan is done; ``heading_rad`` is the smoother's heading now."""
        self._swept_update(heading_rad)
        sweeps = self.plan.sweeps
        while self._index < len(sweeps):
            direction, angle = sweeps[self._index]
            to_go = direction * (angle - self._swept)
            if abs(to_go) >= DONE_RAD:
                return to_go
            self._index += 1
            self._swept = 0.0
        return None

    def _swept_update(self, heading_rad: float) -> None:
        if self._index < len(self.plan.sweeps):
            direction = self.plan.sweeps[self._index][0]
            self._swept += direction * wrap_pi(heading_rad - self._last)
        self._last = heading_rad


class PathOffset:
    """Where the aircraft is from where a heading reference would have taken it, m.

    A virtual aircraft starts where the aircraft is and flies the headings it is given
    exactly, as :func:`predict_turn` has it without lag: each guidance period from
    ``psi_k`` to ``psi_k + r_k dt`` at the airspeed ``V``, drifting with the wind ``w``
    estimated at the start:

        p_ref += (V u(psi_k + r_k dt / 2) + w) dt,

    ``u`` the (north, east) unit vector of a heading. The offset is the aircraft's position
    less ``p_ref``: its lag behind the reference, and whatever else the prediction does
    not model (the flight path of a banked aircraft trails its nose by about
    ``alpha sin(phi)``, 2 deg in the MH850's turns; a different airspeed). The guidance
    gives it a lead turn's reference, then the turn's final heading: the path planned for
    the aircraft, whatever the straight phase corrects afterwards. Call :meth:`given` once a
    period.

    Parameters
    ----------
    north_m, east_m : float
        The aircraft's position at the start, m.
    wind_north_mps, wind_east_mps : float
        The wind estimate at the start, m/s.
    """

    __slots__ = ("_east", "_north", "_wind_east", "_wind_north")

    def __init__(self, north_m: float, east_m: float, wind_north_mps: float = 0.0,
                 wind_east_mps: float = 0.0) -> None:
        self._north, self._east = north_m, east_m
        self._wind_north, self._wind_east = wind_north_mps, wind_east_mps

    def given(self, reference_rad: float, rate_radps: float, airspeed_mps: float,
              dt: float) -> None:
        """The virtual aircraft flies the heading ``reference_rad``, turning at
        ``rate_radps``, for the next ``dt``."""
        mid = reference_rad + 0.5 * rate_radps * dt
        self._north += (airspeed_mps * math.cos(mid) + self._wind_north) * dt
        self._east += (airspeed_mps * math.sin(mid) + self._wind_east) * dt

    def offset_m(self, north_m: float, east_m: float) -> tuple[float, float]:
        """The aircraft at ``(north_m, east_m)`` less the virtual aircraft, (north, east) m."""
        return north_m - self._north, east_m - self._east
