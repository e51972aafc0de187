"""Lead turns: the turn at a corner started before its waypoint, so that it lands on the
next line, and the delay the aircraft's trail teaches it.

Reached at the circle, 20 m before a 90 deg corner, a turn of radius
``R = V / turn_rate_limit`` (38.7 m) cannot land on the next line: it ends about 20 m
beyond it, and landing needs an "S" that passes the next course by 40 deg and comes back.
So the turn at a corner of ``dpsi`` starts earlier: from about ``R tan(|dpsi| / 2)`` plus
the roll-in before the corner (:func:`lead_distance_m`, plus the circle's
radius as a margin) the guidance predicts each period where one turn started now would
end (:func:`single_turn`, the smoother's own tracker), and starts it at
the period whose prediction ends nearest to the next line: 51 m before a 90 deg corner.
The corner is flown as an arc tangent to both legs (with the smoother's roll-in and
roll-out), the heading reference never passes the next leg's course, and the path is
shorter than through the corner. The line flown, the CTE and the target stay the old
leg's until the waypoint is reached: inside its circle (the arc of a 90 deg corner passes
about 17 m from it), or, where the arc cannot enter it (``R (1 / cos(dpsi / 2) - 1) >
20 m``, turns of more than about 100 deg: 62 m at the landslide's 135 deg corners), where
the aircraft crosses the corner's bisector, the middle of the turn. No lead turn is flown at the last waypoint, before a
short leg (:meth:`guidance.route.Route.is_short`: its turn joins the line after that
leg), where the turn would land past the next waypoint's circle, or where the leg began
already past its lead point by more than the no-correction zone (a late lead turn would
overshoot): those turns are planned at the circle.

The aircraft trails its reference through a turn, so its path lands past the reference's:
the lead turn starts a delay ``tau`` earlier (the prediction's margin less
``V sin|dpsi| tau``), and the aircraft teaches ``tau``. From each lead turn's start the
guidance follows where the aircraft is from where the turn as planned (then straight on)
would have taken it (:class:`guidance.turn_execution.PathOffset`), past the line.
``LANDING_S`` after the turn that offset, if the aircraft stayed inside the no-correction
zone (nothing has moved it since), or else the farthest it got less half the zone, over
``V sin|dpsi|``, is the turn's delay; it is taken in with the gain ``lead_delay_gain``
into the delay of its class of turn angle (45, 90 or 135 deg: the trail does not scale
with ``sin|dpsi|`` alone), each starting at ``lead_delay_s``. So the turns land on the
line and no correction follows them: the JSBSim MH850, whose flight path also trails its
nose by about ``alpha sin(phi)`` (2 deg) in a banked turn, otherwise lands a 90 deg turn
2 to 3 m past the line and a 135 deg one 3 to 4 m short.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from guidance.angles import wrap_pi
from guidance.cross_track import Leg
from guidance.route import Route
from guidance.settings import GuidanceSettings
from guidance.smoother import ReferenceSmoother
from guidance.turn_execution import PathOffset
from guidance.turns import DONE_RAD, TurnModel, TurnPlan, leg_heading, predict_turn

__all__ = ["LANDING_S", "MAX_LEAD_DELAY_S", "LeadTurns", "delay_class", "lead_distance_m",
           "single_turn"]

#: How long after a lead turn's reference ended its landing is followed, s: the aircraft's
#: own turn ends within about 1 s of the reference's, and its heading, which passes the
#: leg's by a few degrees then, is back on it within about 4 s.
LANDING_S = 5.0
#: Bound on the lead turns' learnt delay, s.
MAX_LEAD_DELAY_S = 2.0


def delay_class(turn_rad: float) -> int:
    """The class of a turn for its lead delay: ``|dpsi|`` to the nearest 45 deg, in 45 deg
    steps (1, 2, 3 for 30 to 150 deg). The aircraft's trail does not scale with
    ``sin|dpsi|`` alone (its heading loop catches up differently in a long turn: the
    MH850 lands a 135 deg turn 3 to 4 m short where a 90 deg one lands 3 m past), so each
    class learns its own."""
    return round(abs(turn_rad) / (0.25 * math.pi))


def lead_distance_m(turn_rad: float, model: TurnModel) -> float:
    """Nominal lead of a corner: how far before it a plain turn must start to end on the next
    leg, m.

    A constant-rate arc of radius ``R = V / r_max`` tangent to both legs starts
    ``R tan(|dpsi| / 2)`` before the corner. The reference reaches the rate limit only after
    ``r_max / a_max`` (1.8 s at the defaults) and the aircraft follows it ``heading_lag_s``
    behind, so the turn starts earlier by about ``V (r_max / (2 a_max) + heading_lag_s)``.
    The guidance predicts the turn from there on (:func:`single_turn`) to find the
    exact start; this only says when to begin predicting.
    """
    r_max, v = model.turn_rate_limit_radps, model.airspeed_mps
    half = min(abs(turn_rad), math.radians(179.0)) / 2.0
    return v / r_max * math.tan(half) + v * (
        0.5 * r_max / model.turn_acceleration_limit_radps2 + model.heading_lag_s)


def single_turn(north_m: float, east_m: float, heading_rad: float, rate_radps: float,
                leg: Leg, model: TurnModel,
                aircraft_heading_rad: float | None = None) -> tuple[TurnPlan, float, float] | None:
    """The plain turn onto the heading of ``leg`` started now, and how far short of its line
    it ends.

    Parameters are the fields of :class:`guidance.turns.TurnStart` and those of
    :func:`guidance.turns.plan_turn`.

    Returns
    -------
    tuple or None
        ``(plan, margin_m, along_m)``: the one-sweep plan; the distance by which it ends
        short of the line (on the side the aircraft is on now), m, negative when it ends past
        the line; and how far along the leg it ends, m. None when there is less than 1 deg to
        turn.
    """
    to_go = wrap_pi(leg_heading(leg, model) - heading_rad)
    if abs(to_go) < DONE_RAD:
        return None
    sweeps = ((1 if to_go > 0 else -1, abs(to_go)),)
    n, e, duration = predict_turn(north_m, east_m, heading_rad, rate_radps, sweeps, model,
                                  aircraft_heading_rad)
    y_start, y_end = leg.cross_track_m(north_m, east_m), leg.cross_track_m(n, e)
    margin = y_end if y_start > 0 else -y_end if y_start < 0 else -abs(y_end)
    along = leg.along_track_m(n, e)
    return TurnPlan(sweeps, y_end, duration - along / model.airspeed_mps), margin, along


@dataclass(slots=True)
class _Landing:
    """A lead turn's landing, followed for ``LANDING_S`` after the turn's reference ended.

    ``path`` is the aircraft's offset from the turn as planned (flown by the reference,
    then straight on its final heading ``final_rad``), ``line`` the line it lands on,
    ``direction`` its sense (+1 right), ``sine`` its ``|sin(dpsi)|``, ``key`` its class
    (:func:`delay_class`), ``left`` the guidance periods until the measurement (None
    while turning), ``farthest_m`` the largest offset past the line since the turn ended,
    ``corrected`` whether the aircraft has left the no-correction zone since.
    """

    path: PathOffset
    line: Leg
    direction: int
    sine: float
    final_rad: float
    key: int
    left: int | None = None
    farthest_m: float = -math.inf
    corrected: bool = False


class LeadTurns:
    """The lead turn at the corner of the waypoint flown to, and the delays learnt.

    Parameters
    ----------
    route : Route
        The mission's legs.
    smoother : ReferenceSmoother
        The guidance's smoother (its state and limits are read, never changed).
    settings : GuidanceSettings
        ``lead_turns``, ``lead_delay_s``, ``lead_delay_gain``, the circle, the zone, the
        turn radius and the period.

    Attributes
    ----------
    line : int or None
        The leg a lead turn at the target joins; None when its turn is planned only once
        the target is reached (or none is left to fly at this corner).
    corner : bool
        A lead turn is flown, its waypoint not yet reached.
    """

    def __init__(self, route: Route, smoother: ReferenceSmoother,
                 settings: GuidanceSettings) -> None:
        self._route = route
        self._smoother = smoother
        self.configure(settings)
        self.reset()

    def configure(self, settings: GuidanceSettings) -> None:
        """Cache the constants of ``settings`` as floats (at the start and on a retune)."""
        self._enabled = settings.lead_turns
        self._dt = settings.guidance_period_s
        self._radius = settings.proximity_radius_m
        self._zone = settings.max_acceptable_cte_m
        self._turn_radius = settings.turn_radius_m
        self._gain = settings.lead_delay_gain
        self._default_delay_s = settings.lead_delay_s

    def reset(self) -> None:
        """Forget the flight, the delays learnt included."""
        self.line: int | None = None
        self.corner = False
        self._delays: dict[int, float] = {}  # by turn-angle class, see delay_class
        self._reach_key: tuple | None = None  # what _reach_m was computed from
        self._reach_m = math.inf
        self._landing: _Landing | None = None  # a lead turn's, until measured

    def clear(self) -> None:
        """No lead turn in hand, none followed (a resume); the delays are kept."""
        self.line = None
        self.corner = False
        self._landing = None

    def forget_start_distance(self) -> None:
        """Compute where to start predicting anew at the next period (it is kept between
        periods, computed again only when the turn, airspeed, limits or circle change)."""
        self._reach_key = None

    @property
    def delays_s(self) -> dict[int, float]:
        """The delays learnt so far, s, by turn angle (45, 90, 135 deg); a class not in it
        is flown with ``lead_delay_s``."""
        return {45 * key: delay for key, delay in sorted(self._delays.items())}

    def line_after(self, target: int, course_in_rad: float) -> int | None:
        """The leg a lead turn at waypoint ``target`` joins, or None when its turn is planned
        only once it is reached: at the mission's end, or before a short leg (its turn joins
        the line after that leg); ``course_in_rad`` is the course of the line flown to
        ``target``."""
        if not self._enabled:
            return None
        route = self._route
        index = target if target < len(route.legs) else None  # legs[target] leaves target
        if index is None or route.is_short(index, course_in_rad, self._turn_radius):
            return None
        return index

    def aim(self, target: int, course_in_rad: float) -> None:
        """Look for a lead turn at waypoint ``target`` (see :meth:`line_after`)."""
        self.line = self.line_after(target, course_in_rad)

    def end_corner(self) -> bool:
        """Whether a lead turn's waypoint was being waited for; it is not any more."""
        corner, self.corner = self.corner, False
        return corner

    def drop_landing(self) -> None:
        """Follow no landing (a turn is planned at a circle)."""
        self._landing = None

    def start(self, north: float, east: float, heading: float, speed: float, track: Leg,
              wind: tuple[float, float]) -> TurnPlan | None:
        """The turn at the target's lead if it starts now, the aircraft flying ``track``, a
        line that ends at the target; else None. A turn started is the corner's
        (:attr:`corner`) and its landing is followed.

        Parameters
        ----------
        north, east, heading : float
            The aircraft's position, m, and heading, rad.
        speed : float
            Its ground speed, m/s.
        track : Leg
            The line flown.
        wind : tuple of float
            The wind estimate ``(north, east)``, m/s.
        """
        plan = self._plan(north, east, heading, speed, track, wind)
        if plan is None:
            return None
        smoother = self._smoother
        direction, angle = plan.sweeps[0]
        self._landing = (_Landing(
            PathOffset(north, east, wind[0], wind[1]),
            self._route.legs[self.line], direction, abs(math.sin(angle)),
            smoother.heading_rad + direction * angle, delay_class(angle))
            if self._gain > 0.0 and abs(math.sin(angle)) > 0.5 else None)
        self.corner = True
        return plan

    def _plan(self, north: float, east: float, heading: float, speed: float, track: Leg,
              wind: tuple[float, float]) -> TurnPlan | None:
        """The plan of :meth:`start` (module docstring)."""
        line = self._route.legs[self.line]
        to_corner = track.length_m - track.along_track_m(north, east)
        turn = wrap_pi(line.course_rad - track.course_rad)
        smoother = self._smoother
        # where to start predicting depends on the turn, the airspeed, the smoother's limits
        # and the circle only (not on the wind, the lag is 0): computed again only when one
        # of those changes (a new corner, a retune, a resume), not every period
        key = (turn, smoother.airspeed_mps, smoother.turn_rate_limit_radps,
               smoother.turn_acceleration_limit_radps2, self._radius)
        if key != self._reach_key:
            self._reach_key = key
            self._reach_m = lead_distance_m(
                turn, TurnModel.of_smoother(smoother, wind[0], wind[1], 0.0)) + self._radius
        if abs(turn) < DONE_RAD or to_corner > self._reach_m:
            return None  # nothing to turn, or not yet near the lead point
        model = TurnModel.of_smoother(smoother, wind[0], wind[1], 0.0)
        found = single_turn(north, east, smoother.heading_rad, smoother.turn_rate_radps, line,
                            model, heading)
        if found is None:
            return None
        plan, margin, along = found
        # the margin shrinks by about speed * dt * sin(turn) per step; the aircraft, behind
        # the reference by the delay, lands that much farther
        per_second = speed * abs(math.sin(turn))
        margin -= per_second * self._delays.get(delay_class(turn), self._default_delay_s)
        if margin < -self._zone or along > line.length_m - self._radius:
            # past the lead point already (the leg began inside it), or landing past the
            # next waypoint: no lead turn at this corner, its turn is planned at the circle
            self.line = None
            return None
        # start at the step nearest to the landing exactly on the line
        return plan if margin <= 0.5 * per_second * self._dt else None

    def turn_ended(self) -> None:
        """The lead turn's reference has ended: its landing is measured ``LANDING_S`` on."""
        if self._landing is not None:
            self._landing.left = round(LANDING_S / self._dt)

    def measure(self, north: float, east: float) -> None:
        """After a lead turn's reference ended, follow the aircraft's offset from the path
        planned for it, past the line; ``LANDING_S`` later take it, as a delay, into the
        delay of the turn's class (module docstring). Once a period, before the smoother's
        step."""
        landing = self._landing
        if landing is None or landing.left is None:
            return  # none, or still turning
        d_north, d_east = landing.path.offset_m(north, east)
        line = landing.line
        # the line's right normal is (-unit_east, unit_north); past the line is toward the
        # outside of the turn
        past = -landing.direction * (line.unit_north * d_east - line.unit_east * d_north)
        landing.farthest_m = max(landing.farthest_m, past)
        cte = line.cross_track_m(north, east)
        landing.corrected = landing.corrected or not -self._zone <= cte <= self._zone
        if landing.left > 1:
            landing.left -= 1
            return
        self._landing = None
        # the aircraft settled where the straight phase left it alone (inside the zone):
        # aim that at the line; else the straight phase has moved it since, and the
        # farthest it got is aimed at half the zone
        error = landing.farthest_m - 0.5 * self._zone if landing.corrected else past
        speed = self._smoother.airspeed_mps
        delay = self._delays.get(landing.key, self._default_delay_s)
        delay += self._gain * (error / (speed * landing.sine) - delay)
        self._delays[landing.key] = max(-MAX_LEAD_DELAY_S, min(MAX_LEAD_DELAY_S, delay))

    def follow(self) -> None:
        """The path planned for the aircraft takes the smoother's new reference while the
        turn lasts, then straight on its final heading. Once a period, after the step."""
        landing = self._landing
        if landing is None:
            return
        smoother = self._smoother
        if landing.left is None:
            landing.path.given(smoother.heading_rad, smoother.turn_rate_radps,
                               smoother.airspeed_mps, self._dt)
        else:
            landing.path.given(landing.final_rad, 0.0, smoother.airspeed_mps, self._dt)
