"""Turn planning: which way, and how far, to turn so the aircraft lands on the next line.

At an ordinary corner the guidance starts one turn at its lead point, before the waypoint
is reached (:mod:`guidance.lead_turns`, with :func:`predict_turn`). This module plans a
turn from where a waypoint is reached, for the turns a lead turn cannot fly.

When a waypoint is reached the aircraft is still on the old leg, up to 20 m (the proximity
radius) before the corner, and its turn radius is about 40 m. Turning straight toward the
new course ("C") then overshoots the new line; between the paddy field's lines, 20 m
apart, a 180 deg turn ends about 60 m beyond the next line. Two turns of opposite
directions ("CC": ``beta`` in direction ``s1``, then back to the leg's heading) land on
it. For two arcs of radius ``rho`` joined at a point (leg frame: ``y`` to the right of the
leg, ``theta`` the heading relative to it, ``s1 = +1`` right) the condition is
``cos(theta1) = (cos(theta0) + 1 + y0 / (s1 rho)) / 2``, the Dubins path to a line: at an
ordinary corner an "S" (past the new course, then back), for the 20 m reversal the "bulb"
(75 deg away from the next line, then 255 deg toward it).

Two arcs joined at a point are not flyable, though: reversing the bank takes seconds. So
the planner predicts each candidate with the smoother's own heading tracker
(:func:`guidance.smoother.track_heading`) at the guidance period, the aircraft flying the
reference heading (behind it by ``heading_lag_s``) at airspeed ``V`` in the estimated
wind, and finds ``beta`` as a root of the predicted cross-track error at the end of the
turn:

1. predict "C"; take it if it ends within ``tolerance_m`` of the line, or short of it
   (the straight-phase law then intercepts the line, no overshoot);
2. otherwise look for the "S" next to each direction's plain turn (``beta`` from where
   the first turn alone reaches the leg's heading, 45 deg on), then, if none lands, scan
   ``beta`` in 45 deg steps for both ``s1``; solve each sign change of the end
   cross-track error (regula falsi), cheapest first, the cost being the time to a fixed
   point far down the leg (the shortest path, as Dubins'), and take the cheapest that
   lands on the line before the circle of the waypoint the leg leads to
   (``latest_landing_m``): a turn that skipped the leg would reach that waypoint before
   being on its line. A two-turn plan turns at most half a turn more than the plain turn,
   ``beta + gamma <= |dpsi| + pi`` (the bulb, ``pi + 2 acos(d / 2R)``, always does): a
   few metres off a line at a waypoint straight ahead, a loop and a loop back can land
   exactly where the plain turn overshoots by a few metres, which the straight phase takes
   out. This is what picks the bulb for the paddy field (about 55 deg away
   and 235 deg back with the smoother's limits): the loop the other way lands in the
   middle of the line, past its first waypoint;
3. no "CC" lands (rare): take "C".

The plan is a list of heading sweeps ``(direction, angle)`` that
:class:`guidance.turn_execution.TurnExecution` feeds to the smoother as forced-direction
turns, so the flown reference is the predicted one. The aircraft is not quite on the
reference (it lags it while the bank builds up): 30 deg before the end of the first of
two turns the plan is solved again from the state then (:func:`revise_turn`, same shape,
only the rest of the first turn changes), which takes out most of the error of the
roll-in. A prediction costs
a few hundred tracker steps (0.1 to 0.5 ms); plans are made only when a waypoint is
reached, and revised once.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from itertools import pairwise
from typing import NamedTuple

from guidance.angles import wrap_pi
from guidance.cross_track import Leg
from guidance.smoother import track_heading

__all__ = ["DONE_RAD", "TurnModel", "TurnPlan", "TurnStart", "heading_for_course",
           "leg_heading", "plan_turn", "predict_turn", "revise_turn"]

_TWO_PI = 2.0 * math.pi
#: A sweep counts as done within this angle of its end, rad (the tracker's linear zone
#: then finishes it).
DONE_RAD = math.radians(1.0)
_SCAN_POINTS = 8
_S_STEP_RAD = math.radians(45.0)
_ROOT_ITERATIONS = 8
#: Slack on ``latest_landing_m`` when screening the scan's brackets, m.
_SCAN_MARGIN_M = 60.0
_MAX_STEPS = 2000


@dataclass(frozen=True, slots=True)
class TurnModel:
    """What a prediction needs: the tracker's limits and the aircraft's motion.

    Attributes
    ----------
    turn_rate_limit_radps, turn_acceleration_limit_radps2, dt_s : float
        The smoother's limits and step.
    airspeed_mps : float
        Airspeed, m/s.
    wind_north_mps, wind_east_mps : float
        Wind estimate, m/s.
    heading_lag_s : float
        Time constant of the aircraft's heading behind the reference (heading loop and roll
        response), s; 0 for an aircraft on the reference.
    """

    turn_rate_limit_radps: float
    turn_acceleration_limit_radps2: float
    dt_s: float
    airspeed_mps: float
    wind_north_mps: float = 0.0
    wind_east_mps: float = 0.0
    heading_lag_s: float = 0.0

    @classmethod
    def of_smoother(cls, smoother, wind_north_mps: float, wind_east_mps: float,
                    heading_lag_s: float) -> TurnModel:
        """The model of a :class:`guidance.smoother.ReferenceSmoother`'s limits, step and
        airspeed now, in the wind ``(wind_north_mps, wind_east_mps)``."""
        return cls(smoother.turn_rate_limit_radps, smoother.turn_acceleration_limit_radps2,
                   smoother.dt_s, smoother.airspeed_mps, wind_north_mps, wind_east_mps,
                   heading_lag_s)


@dataclass(frozen=True, slots=True)
class TurnPlan:
    """Heading sweeps of a turn and where it is predicted to end.

    Attributes
    ----------
    sweeps : tuple of (int, float)
        ``(direction, angle)``: +1 right (clockwise), -1 left; angle >= 0, rad.
    end_cross_track_m : float
        Predicted cross-track error on the leg when the turn ends, m.
    cost_s : float
        Predicted duration of the turn minus the distance it lands down the leg over the
        airspeed (the time to a fixed point far down the leg, less a constant), s.
    """

    sweeps: tuple[tuple[int, float], ...]
    end_cross_track_m: float
    cost_s: float

    @property
    def kind(self) -> str:
        """``"C"`` for one turn, ``"CC"`` for away-then-back."""
        return "C" * len(self.sweeps)


def predict_turn(north_m: float, east_m: float, heading_rad: float, rate_radps: float,
                 sweeps, model: TurnModel,
                 aircraft_heading_rad: float | None = None) -> tuple[float, float, float]:
    """Fly the sweeps with the heading tracker; return ``(north, east, duration)``.

    Mirrors :class:`guidance.turn_execution.TurnExecution` step for step: each period the
    sweep still to go is the tracker's ``to_go``, and a sweep ends within ``DONE_RAD`` of its
    end. The aircraft's heading follows the reference with the lag ``model.heading_lag_s``,
    starting from ``aircraft_heading_rad`` (the reference when omitted).
    """
    r_max, a_max, dt = (model.turn_rate_limit_radps, model.turn_acceleration_limit_radps2,
                        model.dt_s)
    v, w_north, w_east = model.airspeed_mps, model.wind_north_mps, model.wind_east_mps
    follow = 1.0 - math.exp(-dt / model.heading_lag_s) if model.heading_lag_s > 0 else 1.0
    flown = heading_rad if aircraft_heading_rad is None else (
        heading_rad + wrap_pi(aircraft_heading_rad - heading_rad))
    steps = 0
    for direction, angle in sweeps:
        swept = 0.0
        while steps < _MAX_STEPS:
            to_go = direction * (angle - swept)
            if abs(to_go) < DONE_RAD:
                break
            new_heading, rate_radps = track_heading(heading_rad, rate_radps, to_go, r_max,
                                                    a_max, dt)
            # the aircraft is given this reference now and flies the next period with it,
            # turning at its rate: toward new_heading + rate dt, behind it by the lag
            new_flown = flown + follow * (new_heading + rate_radps * dt - flown)
            mid = 0.5 * (flown + new_flown)
            north_m += (v * math.cos(mid) + w_north) * dt
            east_m += (v * math.sin(mid) + w_east) * dt
            swept += direction * (new_heading - heading_rad)
            heading_rad, flown = new_heading, new_flown
            steps += 1
    return north_m, east_m, steps * dt


def heading_for_course(course_rad: float, wind_north_mps: float, wind_east_mps: float,
                       airspeed_mps: float) -> float:
    """Heading that makes good ``course_rad`` in the wind (the wind triangle).

    ``psi = chi - asin(w_x / V)``, ``w_x = w_E cos(chi) - w_N sin(chi)`` the wind's
    component to the right of the course; ``w_x / V`` is clipped to +-0.9 (a wind near the
    airspeed leaves no heading that makes the course good).
    """
    cross = (wind_east_mps * math.cos(course_rad)
             - wind_north_mps * math.sin(course_rad)) / airspeed_mps
    return course_rad - math.asin(max(-0.9, min(0.9, cross)))


def leg_heading(leg: Leg, model: TurnModel) -> float:
    """Heading that flies the leg's course in the model's wind."""
    return heading_for_course(leg.course_rad, model.wind_north_mps, model.wind_east_mps,
                              model.airspeed_mps)


class TurnStart(NamedTuple):
    """Where a turn is planned from: the aircraft's position and the smoother's state now.

    Attributes
    ----------
    north_m, east_m : float
        Aircraft position, m.
    heading_rad, rate_radps : float
        The smoother's heading reference, rad, and turn rate, rad/s, now.
    aircraft_heading_rad : float or None
        The aircraft's heading now, for the lag model; the reference's when None.
    """

    north_m: float
    east_m: float
    heading_rad: float
    rate_radps: float
    aircraft_heading_rad: float | None = None


def plan_turn(start: TurnStart, leg: Leg, model: TurnModel, tolerance_m: float,
              latest_landing_m: float | None = None) -> TurnPlan | None:
    """Plan the turn from the current reference onto the line of ``leg`` (module docstring).

    Parameters
    ----------
    start : TurnStart
        The aircraft's position and the smoother's heading and turn rate now.
    leg : Leg
        The leg whose line to join.
    model : TurnModel
        Tracker limits, airspeed and wind.
    tolerance_m : float
        A turn ending within this distance of the line lands on it, m.
    latest_landing_m : float, optional
        A two-turn plan must land at most this far along the leg (before the circle of
        the waypoint it leads to); the leg's length when omitted.

    Returns
    -------
    TurnPlan or None
        None when the heading already is the leg's (less than 1 deg to turn).
    """
    target = leg_heading(leg, model)
    to_go = wrap_pi(target - start.heading_rad)
    if abs(to_go) < DONE_RAD:
        return None
    latest = leg.length_m if latest_landing_m is None else latest_landing_m
    planner = _Planner(start, leg, model, target, tolerance_m, latest)
    single = ((1 if to_go > 0 else -1, abs(to_go)),)
    y_single, _, cost_single = planner.predict(single)
    y_start = leg.cross_track_m(start.north_m, start.east_m)
    # short of the line (same side as now, not at it): the straight law intercepts it
    if abs(y_single) <= tolerance_m or (y_single * y_start > 0
                                        and abs(y_single) < abs(y_start)):
        return TurnPlan(single, y_single, cost_single)
    plan = planner.two_turns(to_go)
    return plan if plan is not None else TurnPlan(single, y_single, cost_single)


@dataclass(frozen=True, slots=True)
class _Planner:
    """The search of :func:`plan_turn` for a two-turn plan: ``target`` the leg's heading in
    the wind, ``latest`` the farthest along the leg a plan may land, m."""

    start: TurnStart
    leg: Leg
    model: TurnModel
    target: float
    tolerance_m: float
    latest: float

    def predict(self, sweeps) -> tuple[float, float, float]:
        """End cross-track error, how far along the leg the turn lands, and the cost: the
        time to a fixed point far down the leg, less a constant."""
        start, leg = self.start, self.leg
        n, e, duration = predict_turn(start.north_m, start.east_m, start.heading_rad,
                                      start.rate_radps, sweeps, self.model,
                                      start.aircraft_heading_rad)
        along = leg.along_track_m(n, e)
        return leg.cross_track_m(n, e), along, duration - along / self.model.airspeed_mps

    def sweeps_for(self, s1: int, beta: float):
        """``beta`` in direction ``s1``, then back to the target heading."""
        gamma = (s1 * (self.start.heading_rad + s1 * beta - self.target)) % _TWO_PI
        if gamma > _TWO_PI - 1e-9:  # beta turns exactly to the target heading
            gamma = 0.0
        return ((s1, beta), (-s1, gamma))

    def solve(self, s1: int, low: float, y_low: float, high: float, y_high: float):
        """A plan landing on the line for beta in [low, high], where the end CTE changes
        sign (Illinois regula falsi), or None if it lands too late or not on the line."""
        side = 0
        for _ in range(_ROOT_ITERATIONS):
            beta = (low * y_high - high * y_low) / (y_high - y_low)
            sweeps = self.sweeps_for(s1, beta)
            y, along, cost = self.predict(sweeps)
            if abs(y) <= self.tolerance_m:
                return TurnPlan(sweeps, y, cost) if along <= self.latest else None
            if y * y_high > 0:
                high, y_high = beta, y
                if side == -1:
                    y_low *= 0.5
                side = -1
            else:
                low, y_low = beta, y
                if side == 1:
                    y_high *= 0.5
                side = 1
        return None

    def scan(self, s1: int, betas) -> list:
        """Brackets ``(cost, s1, low, y_low, high, y_high)`` of sign changes of the end CTE
        over increasing ``betas`` on which the return sweep varies continuously (it grows
        with beta, and wraps to 0 where beta alone reaches the target heading)."""
        found, previous = [], None
        for beta in betas:
            sweeps = self.sweeps_for(s1, beta)
            y, along, cost = self.predict(sweeps)
            # a bracket landing well past `latest` at both ends cannot qualify
            if (previous is not None and previous[1] * y <= 0 and sweeps[1][1] > previous[3]
                    and min(along, previous[4]) <= self.latest + _SCAN_MARGIN_M):
                found.append((min(cost, previous[2]), s1, previous[0], previous[1], beta, y))
            previous = (beta, y, cost, sweeps[1][1], along)
        return found

    def two_turns(self, to_go: float) -> TurnPlan | None:
        """The cheapest "CC" that lands, turning at most half a turn more than the plain
        turn of ``to_go``: first the overshoot-and-back "S" next to each direction's plain
        turn, then all of beta; None when none lands."""
        heading_rad, target = self.start.heading_rad, self.target
        for stage in ("s", "all"):
            brackets = []
            for s1 in (1, -1):
                wrap = (s1 * (target - heading_rad)) % _TWO_PI
                if stage == "s":
                    betas = [wrap, wrap + _S_STEP_RAD] if wrap + _S_STEP_RAD < _TWO_PI else []
                else:
                    betas = sorted({(k + 0.5) * _TWO_PI / _SCAN_POINTS
                                    for k in range(_SCAN_POINTS)} | {wrap})
                brackets += self.scan(s1, [beta for beta in betas if beta > 0.0])
            plans = [plan for plan in (self.solve(*bracket[1:]) for bracket in sorted(brackets))
                     if plan is not None and sum(angle for _, angle in plan.sweeps)
                     <= abs(to_go) + math.pi]
            if plans:
                return min(plans, key=lambda plan: plan.cost_s)
        return None


def revise_turn(start: TurnStart, leg: Leg, model: TurnModel, tolerance_m: float,
                direction: int, remaining_rad: float) -> TurnPlan | None:
    """Re-solve the first turn of a two-turn plan in flight, from the state now.

    The plan keeps its shape, ``direction`` (the first turn's) then back to the leg's
    heading; only how much of the first turn is left changes, searched within 40 deg of
    ``remaining_rad``. None when no such turn lands on the line (the plan in hand stays).
    Parameters as :func:`plan_turn`'s.
    """
    target = leg_heading(leg, model)
    north_m, east_m, heading_rad, rate_radps, aircraft_heading_rad = start

    def predict(beta: float):
        gamma = (direction * (heading_rad + direction * beta - target)) % _TWO_PI
        sweeps = ((direction, beta), (-direction, gamma))
        n, e, duration = predict_turn(north_m, east_m, heading_rad, rate_radps, sweeps, model,
                                      aircraft_heading_rad)
        along = leg.along_track_m(n, e)
        return sweeps, leg.cross_track_m(n, e), duration - along / model.airspeed_mps, gamma

    betas = [remaining_rad + math.radians(d) for d in range(-40, 41, 10)]
    points = [predict(beta) for beta in betas if beta > DONE_RAD]
    best = None
    for (s_a, y_a, _, g_a), (s_b, y_b, _, g_b) in pairwise(points):
        if y_a * y_b > 0 or g_b < g_a:  # no sign change, or the return sweep wrapped
            continue
        low, high = s_a[0][1], s_b[0][1]
        for _ in range(_ROOT_ITERATIONS):
            beta = (low * y_b - high * y_a) / (y_b - y_a)
            sweeps, y, cost, _ = predict(beta)
            if abs(y) <= tolerance_m:
                if best is None or abs(beta - remaining_rad) < abs(best[0] - remaining_rad):
                    best = (beta, TurnPlan(sweeps, y, cost))
                break
            if y * y_b > 0:
                high, y_b = beta, y
            else:
                low, y_a = beta, y
    return None if best is None else best[1]
