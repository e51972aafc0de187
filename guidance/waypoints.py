"""Waypoint guidance: phases, proximity circle, no-correction zone, mission end, loop.

Every guidance period (0.1 s) :meth:`WaypointGuidance.update` reads the aircraft's
position, ground velocity and heading in the local frame and gives the references
``u_ref``, ``h_ref``, ``psi_ref`` with the active leg, the cross-track error and the phase,
as in the paper's "Guidance Algorithm":

* **approach**: from where the guidance is engaged to the first waypoint;
* **turn**: onto the next leg at the turn-rate limit, from the corner's *lead point*
  (``lead_turns``, below) or, where no lead turn fits, when the waypoint is reached. A
  turn planned at the waypoint (:mod:`guidance.turns`) is one turn toward the leg when
  that lands on its line, else away-then-back, which lands on it (an "S" at a corner of
  90 deg or more, the wide "bulb" turn between the paddy field's lines 20 m apart); the
  smoother flies it;
* **straight**: along the leg, with the cross-track correction acting only outside the
  no-correction zone ``|CTE| <= max_acceptable_cte_m``;
* **done**: after the last waypoint (unless ``loop``), holding the last leg's line.

Lead turns. Reached at the circle, 20 m before a 90 deg corner, a turn of radius
``R = V / turn_rate_limit`` (38.7 m) cannot land on the next line: it ends about 20 m
beyond it, and landing needs an "S" that passes the next course by 40 deg and comes back.
So the turn at a corner of ``dpsi`` starts earlier: from about ``R tan(|dpsi| / 2)`` plus
the roll-in before the corner (:func:`guidance.turns.lead_distance_m`, plus the circle's
radius as a margin) the guidance predicts each period where one turn started now would
end (:func:`guidance.turns.single_turn`, the smoother's own tracker), and starts it at
the period whose prediction ends nearest to the next line: 51 m before a 90 deg corner.
The corner is flown as an arc tangent to both legs (with the smoother's roll-in and
roll-out), the heading reference never passes the next leg's course, and the path is
shorter than through the corner. The line flown, the CTE and the target stay the old
leg's until the waypoint is reached: inside its circle (the arc of a 90 deg corner passes
about 17 m from it), or, where the arc cannot enter it (``R (1 / cos(dpsi / 2) - 1) >
20 m``, turns of more than about 100 deg: 62 m at the landslide's 135 deg corners), where
the aircraft crosses the corner's bisector, the middle of the turn. No lead turn is flown
at the last waypoint, before a short leg (its turn joins the line after that leg,
below), where the turn would land past the next waypoint's circle, or
where the leg began already past its lead point by more than the no-correction zone (a
late lead turn would overshoot): those turns are planned at the circle.

The aircraft trails its reference through a turn, so its path lands past the reference's:
the lead turn starts a delay ``tau`` earlier (the prediction's margin less
``V sin|dpsi| tau``), and the aircraft teaches ``tau``. From each lead turn's start the
guidance follows where the aircraft is from where the turn as planned (then straight on)
would have taken it (:class:`guidance.turns.PathOffset`), past the line. ``LANDING_S``
after the turn that offset, if the aircraft stayed inside the no-correction zone (nothing
has moved it since), or else the farthest it got less half the zone, over
``V sin|dpsi|``, is the turn's delay; it is taken in with the gain ``lead_delay_gain``
into the delay of its class of turn angle (45, 90 or 135 deg: the trail does not scale
with ``sin|dpsi|`` alone), each starting at ``lead_delay_s``. So the turns land on the
line and no correction follows them: the JSBSim MH850, whose flight path also trails its
nose by about ``alpha sin(phi)`` (2 deg) in a banked turn, otherwise lands a 90 deg turn
2 to 3 m past the line and a 135 deg one 3 to 4 m short.

Waypoint reached: inside the proximity circle; or, in a lead turn, past the corner's
bisector; or, outside a planned turn, past its "finish line" (the normal to the leg
through it, ``along-track >= leg length``). The last test keeps a waypoint that the
aircraft cannot enter from being circled: with a 20 m circle and a turn radius near
40 m, a pure pursuit of a waypoint close abeam orbits it forever.

A short leg cannot be flown as a line: when it becomes active the guidance plans the turn
straight onto the line of the leg after it, and reaches the short leg's end on the way
(inside its circle, or once flying along the next line past its start). A leg is short
when the turns at its two corners, of ``dpsi_in`` and ``dpsi_out``, do not both fit on
it, each an arc of radius ``R`` tangent to both legs taking ``R tan(|dpsi| / 2)`` of it,
with a turn diameter as the most any leg needs (its sharper corners are turned at the
circle where a lead turn does not fit):

    L < R min(2, tan(|dpsi_in| / 2) + tan(|dpsi_out| / 2)).

The paddy field's 20 m cross legs, between two 90 deg corners, are such legs (less than
``2 R``, 77 m). Its 110 m half lines are not, whatever the airspeed: the waypoint in the
middle of a line is no corner, and the reversal at the line's end needs ``R`` of it. (A
rule on length alone, ``L < 2 R``, made them short in the campaign's fast runs, where
``R`` passes 55 m: the guidance then turned off the line at its middle waypoint, reached
waypoints as "passed" 50 to 100 m from them, and flew loops across the field.)

Commanded course on the line of a leg of course ``chi_leg``:

    chi_c = chi_leg - chi_inf (2 / pi) atan(k' CTE)   if |CTE| > max_acceptable_cte_m,
    chi_c = chi_leg                                     otherwise,

``k' = k pi / (2 chi_inf)`` so that the slope at small errors is the gain ``k``
(``cte_gain_radpm``), and ``chi_inf = max_intercept_deg < 90 deg`` (the vector field of
Nelson et al., IEEE T-RO 2007, with the paper's dead zone). Since ``|chi_c - chi_leg| <
90 deg``, the along-track distance grows at ``V cos(chi_inf)`` or more once the aircraft
flies the commanded course, so every waypoint is reached, in order, without circling. The
correction switches off at the zone's edge with the aircraft still heading in, so the CTE
settles inside the zone rather than on its edge.

Heading from course (wind triangle, ``wind_correction``): with ``w`` the wind estimate
(ground velocity minus air velocity, filtered) and ``w_x`` its component to the right of
``chi_c``, ``psi_c = chi_c - asin(w_x / V)``. The smoother then makes ``psi_c`` feasible.

Cost: an update is a few microseconds; near a lead point, one prediction of a turn per
period (0.1 to 0.3 ms) for about 15 periods; planning a turn at a waypoint, a few
milliseconds (it predicts candidate turns with the smoother).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import IntEnum
from itertools import pairwise
from typing import NamedTuple

from guidance.angles import wrap_pi
from guidance.cross_track import Leg
from guidance.settings import LEG_TOLERANCE_M, GuidanceSettings
from guidance.smoother import ReferenceSmoother
from guidance.turns import (
    DONE_RAD,
    PathOffset,
    TurnExecution,
    TurnModel,
    TurnPlan,
    heading_for_course,
    lead_distance_m,
    plan_turn,
    revise_turn,
    single_turn,
)

__all__ = ["GuidanceReference", "NavState", "Phase", "ReachEvent", "WaypointGuidance"]

#: How long after a lead turn's reference ended its landing is followed, s: the aircraft's
#: own turn ends within about 1 s of the reference's, and its heading, which passes the
#: leg's by a few degrees then, is back on it within about 4 s.
LANDING_S = 5.0
#: Bound on the lead turns' learnt delay, s.
MAX_LEAD_DELAY_S = 2.0
#: A corner's turn is counted at most this in the short-leg test, rad (so ``tan`` of its
#: half stays finite; the test bounds the sum by a turn diameter anyway).
_MAX_CORNER_RAD = math.radians(179.0)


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


@dataclass(slots=True)
class _Landing:
    """A lead turn's landing, followed for ``LANDING_S`` after the turn's reference ended.

    ``path`` is the aircraft's offset from the turn as planned (flown by the reference,
    then straight on its final heading ``final_rad``), ``line`` the line it lands on,
    ``direction`` its sense (+1 right), ``sine`` its ``|sin(dpsi)|``, ``key`` its class
    (:func:`_delay_class`), ``left`` the guidance periods until the measurement (None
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


def _delay_class(turn_rad: float) -> int:
    """The class of a turn for its lead delay: ``|dpsi|`` to the nearest 45 deg, in 45 deg
    steps (1, 2, 3 for 30 to 150 deg). The aircraft's trail does not scale with
    ``sin|dpsi|`` alone (its heading loop catches up differently in a long turn: the
    MH850 lands a 135 deg turn 3 to 4 m short where a 90 deg one lands 3 m past), so each
    class learns its own."""
    return round(abs(turn_rad) / (0.25 * math.pi))


def _points_of(mission) -> list[tuple[float, float, float]]:
    """``(north, east, altitude)`` of each waypoint of a mission or a sequence of points."""
    waypoints = getattr(mission, "waypoints", mission)
    points = []
    for point in waypoints:
        if hasattr(point, "north_m"):
            points.append((float(point.north_m), float(point.east_m), float(point.altitude_m)))
        else:
            north, east, altitude = point
            points.append((float(north), float(east), float(altitude)))
    return points


class WaypointGuidance:
    """The paper's waypoint guidance over a mission in the local frame.

    Parameters
    ----------
    mission : Mission or sequence of (north_m, east_m, altitude_m)
        The waypoints; a :class:`guidance.mission_files.Mission` or its points.
    settings : GuidanceSettings, optional
        Parameters; the defaults when omitted.
    loop : bool, optional
        After the last waypoint, fly back to the first and repeat (persistent monitoring).

    Raises
    ------
    ValueError
        Fewer than two waypoints, or a leg shorter than the proximity radius (including the
        closing leg when looping).
    """

    def __init__(self, mission, settings: GuidanceSettings | None = None, *,
                 loop: bool = False) -> None:
        settings = settings if settings is not None else GuidanceSettings()
        points = _points_of(mission)
        if len(points) < 2:
            raise ValueError(f"a mission needs at least 2 waypoints, got {len(points)}")
        pairs = list(pairwise(range(len(points))))
        if loop:
            pairs.append((len(points) - 1, 0))
        self.points = tuple(points)
        self.loop = loop
        self._pairs = tuple(pairs)
        self._check_legs(settings)
        #: legs[i] runs from waypoint i to waypoint i + 1 (to 0 for the closing leg)
        self.legs = tuple(Leg(points[i][0], points[i][1], points[j][0], points[j][1])
                          for i, j in pairs)
        self.settings = settings
        self._smoother = ReferenceSmoother(settings)
        self._configure(settings)
        self.reset()

    def _check_legs(self, settings: GuidanceSettings) -> None:
        """Raise ValueError if a leg is shorter than the proximity radius of ``settings``."""
        points = self.points
        for i, j in self._pairs:
            length = math.hypot(points[j][0] - points[i][0], points[j][1] - points[i][1])
            if length < settings.proximity_radius_m - LEG_TOLERANCE_M:
                raise ValueError(
                    f"leg from waypoint {i} to waypoint {j} is {length:.1f} m, shorter than "
                    f"the {settings.proximity_radius_m} m proximity radius")

    def _configure(self, settings: GuidanceSettings) -> None:
        """Cache the constants of the update as floats."""
        self._dt = settings.guidance_period_s
        self._radius = settings.proximity_radius_m
        self._zone = settings.max_acceptable_cte_m
        self._chi_inf = math.radians(settings.max_intercept_deg)
        self._k_atan = settings.cte_gain_radpm * math.pi / (2.0 * self._chi_inf)
        self._exit_tol = math.radians(settings.turn_exit_tolerance_deg)
        self._wind_alpha = self._dt / (settings.wind_filter_time_constant_s + self._dt)
        self._turn_radius = settings.turn_radius_m
        self._lead_turns = settings.lead_turns
        self._delay_gain = settings.lead_delay_gain

    def retune(self, settings: GuidanceSettings) -> None:
        """Fly with ``settings`` from the next :meth:`update` on (a parameter changed in
        flight), keeping the flight's state: the target, the leg, a turn in progress (its
        sweeps are kept, the smoother takes the new limits), the lead delays learnt, the
        references and the wind estimate. Before the first update it is the same as
        building the guidance with ``settings``.

        Raises
        ------
        ValueError
            A leg is shorter than the new proximity radius, or the guidance period changes
            (the SIL loop calls the guidance at a fixed rate); nothing is changed then.
        """
        self.check_settings(settings)
        self.settings = settings
        self._smoother.retune(settings)
        self._configure(settings)

    def check_settings(self, settings: GuidanceSettings) -> None:
        """Raise ValueError if this flight cannot take ``settings`` (see :meth:`retune`)."""
        if settings.guidance_period_s != self.settings.guidance_period_s:
            raise ValueError(f"guidance_period_s cannot change in flight "
                             f"({self.settings.guidance_period_s} s)")
        self._check_legs(settings)

    def reset(self) -> None:
        """Forget the flight: the next update starts a new approach."""
        self._started = False
        self._steps = 0
        self._target = 0
        self._leg_index = -1
        self._leg: Leg | None = None
        self._track: Leg | None = None  # the line flown: the leg, or the next after a short one
        self._track_index = -1
        self._short = False
        self._turn: TurnExecution | None = None
        self._turn_line: Leg | None = None  # the line the turn in hand joins
        self._lead_index: int | None = None  # the line a turn at the target's lead joins
        self._corner = False  # a lead turn is flown, its waypoint not yet reached
        self._lead_delays: dict[int, float] = {}  # by turn-angle class, see _delay_class
        self._lead_reach_key: tuple | None = None  # what _lead_reach_m was computed from
        self._lead_reach_m = math.inf
        self._landing: _Landing | None = None  # a lead turn's, until measured
        self._lap = 0
        self._phase = Phase.APPROACH
        self._wind_north = self._wind_east = 0.0
        self.reach_events: list[ReachEvent] = []

    @property
    def phase(self) -> Phase:
        """Current phase."""
        return self._phase

    @property
    def done(self) -> bool:
        """True once the last waypoint has been reached (never when looping)."""
        return self._phase is Phase.DONE

    @property
    def wind_estimate_mps(self) -> tuple[float, float]:
        """Filtered wind estimate ``(north, east)``, m/s (zero without wind correction)."""
        return self._wind_north, self._wind_east

    @property
    def lead_delays_s(self) -> dict[int, float]:
        """The lead turns' delays learnt so far, s, by turn angle (45, 90, 135 deg); a class
        not in it is flown with ``lead_delay_s``."""
        return {45 * key: delay for key, delay in sorted(self._lead_delays.items())}

    @property
    def target(self) -> int:
        """Index of the waypoint flown to (the last one once the mission is done)."""
        return self._target

    @property
    def turn_plan(self) -> TurnPlan | None:
        """The planned turn being flown, if any."""
        return self._turn.plan if self._turn is not None else None

    def _start(self, nav) -> None:
        self._started = True
        self._smoother.reset(self.settings.airspeed_mps, nav.altitude_m, nav.heading_rad)
        first = self.points[0]
        if math.hypot(first[0] - nav.north_m, first[1] - nav.east_m) > self._radius:
            self._leg = self._track = Leg(nav.north_m, nav.east_m, first[0], first[1])
            self._lead_index = self._lead_line_after(0, self._leg.course_rad)
        else:  # engaged inside the first circle: the first waypoint is reached at once
            self._reach(nav.north_m, nav.east_m, nav.heading_rad, passed=False)

    def resume(self, nav, target: int, reference: GuidanceReference | None = None,
               wind_mps: tuple[float, float] | None = None) -> None:
        """Fly from where the aircraft is straight to waypoint ``target``, then on along the
        mission (the mission resumed after a loiter, or a jump to a waypoint).

        The approach is flown as the first one is: a line from the aircraft's position to
        the waypoint (with a lead turn at it where one fits), the waypoint reached inside
        its circle or past its finish line. The references continue from ``reference``
        (the guidance flown until now), so the heading loop sees no jump; the aircraft's
        own heading and altitude when omitted. ``wind_mps`` (north, east) carries the wind
        estimate over. Reach events, laps and the lead delays learnt are kept.

        Raises
        ------
        IndexError
            ``target`` is not a waypoint index.
        """
        if not 0 <= target < len(self.points):
            raise IndexError(f"waypoint {target} is not in 0..{len(self.points) - 1}")
        self._started = True
        if reference is None:
            self._smoother.reset(self.settings.airspeed_mps, nav.altitude_m, nav.heading_rad)
        else:
            self._smoother.reset(reference.u_ref_mps, reference.h_ref_m, reference.psi_ref_rad,
                                 reference.turn_rate_ref_radps)
        if wind_mps is not None:
            self._wind_north, self._wind_east = float(wind_mps[0]), float(wind_mps[1])
        self._turn, self._turn_line, self._short = None, None, False
        self._corner, self._landing = False, None
        self._phase = Phase.APPROACH
        self._target, self._leg_index, self._track_index = target, -1, -1
        self._lead_index = None
        point = self.points[target]
        if math.hypot(point[0] - nav.north_m, point[1] - nav.east_m) > self._radius:
            self._leg = self._track = Leg(nav.north_m, nav.east_m, point[0], point[1])
            self._lead_index = self._lead_line_after(target, self._leg.course_rad)
        else:  # inside its circle already: reached now, on to the leg after it
            if target > 0:  # the line held if it is the last waypoint
                self._leg = self._track = self.legs[target - 1]
                self._leg_index = self._track_index = target - 1
            else:  # the course flown to it is the aircraft's own (see _reach)
                self._leg = None
            self._reach(nav.north_m, nav.east_m, nav.heading_rad, passed=False)

    def _next_leg(self, index: int) -> int | None:
        """Index of the leg after leg ``index``, None at the end of an open mission."""
        if index + 1 < len(self.legs):
            return index + 1
        return 0 if self.loop else None

    def _is_short(self, index: int, course_in_rad: float) -> bool:
        """Whether leg ``index``, entered on the course ``course_in_rad``, is too short to be
        flown as a line (module docstring): the arcs of radius ``R`` tangent to the legs at
        its two corners, of ``dpsi_in`` and ``dpsi_out``, need

            L < R min(2, tan(|dpsi_in| / 2) + tan(|dpsi_out| / 2)).

        Two 90 deg corners need a turn diameter, as do sharper ones (turned at the circle
        where a lead turn does not fit); a corner with no turn needs nothing, so a waypoint
        on a straight line does not make the legs beside it short."""
        following = self._next_leg(index)
        if following is None:
            return False
        leg = self.legs[index]
        need = sum(math.tan(0.5 * min(abs(wrap_pi(turn)), _MAX_CORNER_RAD)) for turn in (
            leg.course_rad - course_in_rad, self.legs[following].course_rad - leg.course_rad))
        return leg.length_m < self._turn_radius * min(2.0, need)

    def _lead_line_after(self, target: int, course_in_rad: float) -> int | None:
        """The leg a lead turn at waypoint ``target`` joins, or None when its turn is planned
        only once it is reached: at the mission's end, or before a short leg (its turn joins
        the line after that leg, see the module docstring); ``course_in_rad`` is the course
        of the line flown to ``target``."""
        if not self._lead_turns:
            return None
        index = target if target < len(self.legs) else None  # legs[target] leaves target
        if index is None or self._is_short(index, course_in_rad):
            return None
        return index

    def _reach(self, north: float, east: float, heading: float, *, passed: bool) -> None:
        """Record the target as reached, make the next leg active and plan the turn."""
        target = self._target
        point = self.points[target]
        self.reach_events.append(ReachEvent(
            target, self._lap, self._steps * self._dt,
            math.hypot(point[0] - north, point[1] - east), passed))
        count = len(self.points)
        if target + 1 < count:
            self._leg_index, self._target = target, target + 1
        elif self.loop:
            self._leg_index, self._target = count - 1, 0
        else:  # mission end: keep the last leg's line
            self._phase = Phase.DONE
            self._turn, self._short = None, False
            self._track, self._track_index = self._leg, self._leg_index
            return
        if self._target == 0:
            self._lap += 1
        # the course flown to the waypoint reached: its leg's, the approach's, or (engaged
        # inside the first circle) the aircraft's heading
        course_in = self._leg.course_rad if self._leg is not None else heading
        self._leg = self.legs[self._leg_index]
        self._lead_index = self._lead_line_after(self._target, self._leg.course_rad)
        previous_track = self._track_index
        # a short leg cannot be flown as a line: turn straight onto the next leg's line,
        # and take this leg's end on the way
        self._short = self._is_short(self._leg_index, course_in)
        self._track_index = self._next_leg(self._leg_index) if self._short else self._leg_index
        self._track = self.legs[self._track_index]
        if self._corner:  # reached during its lead turn, which goes on onto this line
            self._corner = False
            return
        if self._track_index == previous_track:
            return  # already on (or turning onto) this line: a short leg's end was reached
        self._phase = Phase.TURN
        self._landing = None
        self._plan_turn(north, east, heading)

    def _turn_model(self, heading_lag_s: float | None = None) -> TurnModel:
        smoother = self._smoother
        lag = self.settings.heading_lag_s if heading_lag_s is None else heading_lag_s
        return TurnModel(smoother.turn_rate_limit_radps, smoother.turn_acceleration_limit_radps2,
                         smoother.dt_s, smoother.airspeed_mps, self._wind_north,
                         self._wind_east, lag)

    def _plan_turn(self, north: float, east: float, heading: float) -> None:
        """Plan the turn onto the tracked line from the smoother's state now."""
        smoother = self._smoother
        plan = plan_turn(north, east, smoother.heading_rad, smoother.turn_rate_radps,
                         self._track, self._turn_model(), 0.5 * self._zone,
                         self._track.length_m - self._radius, heading)
        self._turn = TurnExecution(plan, smoother.heading_rad) if plan is not None else None
        self._turn_line = self._track

    def _lead_turn(self, north: float, east: float, heading: float,
                   speed: float) -> TurnPlan | None:
        """The turn at the target's lead if it starts now (module docstring), the aircraft
        flying the line of a leg that ends at the target; else None."""
        line, track = self.legs[self._lead_index], self._track
        to_corner = track.length_m - track.along_track_m(north, east)
        turn = wrap_pi(line.course_rad - track.course_rad)
        smoother = self._smoother
        # where to start predicting depends on the turn, the airspeed, the smoother's limits
        # and the circle only (not on the wind, the lag is 0): computed again only when one
        # of those changes (a new corner, a retune, a resume), not every period
        key = (turn, smoother.airspeed_mps, smoother.turn_rate_limit_radps,
               smoother.turn_acceleration_limit_radps2, self._radius)
        if key != self._lead_reach_key:
            self._lead_reach_key = key
            self._lead_reach_m = lead_distance_m(turn, self._turn_model(0.0)) + self._radius
        if abs(turn) < DONE_RAD or to_corner > self._lead_reach_m:
            return None  # nothing to turn, or not yet near the lead point
        model = self._turn_model(0.0)
        found = single_turn(north, east, smoother.heading_rad, smoother.turn_rate_radps, line,
                            model, heading)
        if found is None:
            return None
        plan, margin, along = found
        # the margin shrinks by about speed * dt * sin(turn) per step; the aircraft, behind
        # the reference by the delay, lands that much farther
        per_second = speed * abs(math.sin(turn))
        margin -= per_second * self._lead_delays.get(_delay_class(turn),
                                                      self.settings.lead_delay_s)
        if margin < -self._zone or along > line.length_m - self._radius:
            # past the lead point already (the leg began inside it), or landing past the
            # next waypoint: no lead turn at this corner, its turn is planned at the circle
            self._lead_index = None
            return None
        # start at the step nearest to the landing exactly on the line
        return plan if margin <= 0.5 * per_second * self._dt else None

    def _measure_landing(self, north: float, east: float) -> None:
        """After a lead turn's reference ended, follow the aircraft's offset from the path
        planned for it, past the line; ``LANDING_S`` later take it, as a delay, into the
        delay of the turn's class (module docstring)."""
        landing = self._landing
        if landing.left is None:
            return  # still turning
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
        delay = self._lead_delays.get(landing.key, self.settings.lead_delay_s)
        delay += self._delay_gain * (error / (speed * landing.sine) - delay)
        self._lead_delays[landing.key] = max(-MAX_LEAD_DELAY_S, min(MAX_LEAD_DELAY_S, delay))

    def _revise_turn(self, north: float, east: float, heading: float) -> None:
        """Re-solve the first turn of the plan being flown from the state now."""
        smoother = self._smoother
        direction, left = self._turn.first_turn_left
        plan = revise_turn(north, east, smoother.heading_rad, smoother.turn_rate_radps,
                           self._turn_line, self._turn_model(), 0.5 * self._zone, direction,
                           left, heading)
        if plan is None:
            self._turn.revised = True  # keep the plan in hand
        else:
            self._turn = TurnExecution(plan, smoother.heading_rad, revised=True)

    def update(self, nav) -> GuidanceReference:
        """One guidance period.

        Parameters
        ----------
        nav : NavState
            Or any object with its attributes (``airspeed_mps`` may be missing).

        Returns
        -------
        GuidanceReference
        """
        north, east = nav.north_m, nav.east_m
        v_north, v_east, heading = nav.v_north_mps, nav.v_east_mps, nav.heading_rad
        ground_speed = math.hypot(v_north, v_east)
        # ground course; the heading when too slow for a meaningful one
        flown = math.atan2(v_east, v_north) if ground_speed > 1.0 else heading
        if not self._started:
            self._start(nav)
        smoother = self._smoother
        speed = getattr(nav, "airspeed_mps", None) or smoother.airspeed_mps
        if self.settings.wind_correction:
            alpha = self._wind_alpha
            self._wind_north += alpha * (v_north - speed * math.cos(heading) - self._wind_north)
            self._wind_east += alpha * (v_east - speed * math.sin(heading) - self._wind_east)

        if self._phase is not Phase.DONE:
            end = self.points[self._target]
            inside = math.hypot(end[0] - north, end[1] - east) <= self._radius
            if self._corner:  # past the corner's bisector, the middle of its lead turn
                line = self.legs[self._lead_index]
                past = (line.unit_north + self._leg.unit_north) * (north - end[0]) + (
                    line.unit_east + self._leg.unit_east) * (east - end[1]) >= 0.0
            elif self._turn is not None:  # a planned turn is finite: only the circle counts
                past = False
            elif self._short:  # past the start of the next leg's line, flying along it
                track = self._track
                past = (track.along_track_m(north, east) >= 0.0
                        and math.cos(flown - track.course_rad) > 0.0)
            else:
                past = self._leg.along_track_m(north, east) >= self._leg.length_m
            if inside or past:
                self._reach(north, east, heading, passed=not inside)

        if self._landing is not None:
            self._measure_landing(north, east)
        to_go = None
        if (self._lead_index is not None and self._turn is None and not self._short
                and self._phase is not Phase.DONE):
            plan = self._lead_turn(north, east, heading, ground_speed)
            if plan is not None:
                self._turn = TurnExecution(plan, smoother.heading_rad, lead=True)
                direction, angle = plan.sweeps[0]
                self._landing = (_Landing(
                    PathOffset(north, east, self._wind_north, self._wind_east),
                    self.legs[self._lead_index], direction, abs(math.sin(angle)),
                    smoother.heading_rad + direction * angle, _delay_class(angle))
                    if self._delay_gain > 0.0 and abs(math.sin(angle)) > 0.5 else None)
                self._turn_line = self.legs[self._lead_index]
                self._corner = True
                self._phase = Phase.TURN
        if self._turn is not None and self._turn.due_for_revision:
            self._revise_turn(north, east, heading)
        planned = self._turn is not None
        if planned:
            to_go = self._turn.to_go(smoother.heading_rad)
            if to_go is None:  # the planned turn is over
                if self._turn.lead and self._landing is not None:
                    self._landing.left = round(LANDING_S / self._dt)
                self._turn = None
                self._phase = Phase.STRAIGHT
                if self._corner:  # a lead turn that ended short of its corner's bisector
                    end = self.points[self._target]
                    self._reach(north, east, heading, passed=math.hypot(
                        end[0] - north, end[1] - east) > self._radius)

        track = self._track
        cte = track.cross_track_m(north, east)
        course = track.course_rad
        if cte > self._zone or cte < -self._zone:
            course -= self._chi_inf * (2.0 / math.pi) * math.atan(self._k_atan * cte)
        if (not planned and self._phase is Phase.TURN
                and abs(wrap_pi(course - flown)) < self._exit_tol):
            self._phase = Phase.STRAIGHT
        wind_n, wind_e = self._wind_north, self._wind_east
        heading_cmd = (heading_for_course(course, wind_n, wind_e, speed) if wind_n or wind_e
                       else course)
        smoother.step(self.settings.airspeed_mps, self.points[self._target][2], heading_cmd,
                      to_go)
        landing = self._landing
        if landing is not None:  # the planned turn, then straight on its final heading
            if landing.left is None:
                landing.path.given(smoother.heading_rad, smoother.turn_rate_radps,
                                   smoother.airspeed_mps, self._dt)
            else:
                landing.path.given(landing.final_rad, 0.0, smoother.airspeed_mps, self._dt)
        self._steps += 1
        return GuidanceReference(smoother.airspeed_mps, smoother.altitude_m,
                                 smoother.heading_rad, smoother.turn_rate_radps,
                                 self._track_index, self._target, cte, self._phase)
