"""Waypoint guidance: phases, proximity circle, no-correction zone, mission end, loop.

Every guidance period (0.1 s) :meth:`WaypointGuidance.update` reads the aircraft's
position, ground velocity and heading in the local frame and gives the references
``u_ref``, ``h_ref``, ``psi_ref`` with the active leg, the cross-track error and the phase,
as in the paper's "Guidance Algorithm":

* **approach**: from where the guidance is engaged to the first waypoint;
* **turn**: onto the next leg at the turn-rate limit, from the corner's *lead point*
  (``lead_turns``, :mod:`guidance.lead_turns`) or, where no lead turn fits, when the
  waypoint is reached. A turn planned at the waypoint (:mod:`guidance.turns`) is one turn
  toward the leg when that lands on its line, else away-then-back, which lands on it (an
  "S" at a corner of 90 deg or more, the wide "bulb" turn between the paddy field's lines
  20 m apart); the smoother flies it;
* **straight**: along the leg, with the cross-track correction acting only outside the
  no-correction zone ``|CTE| <= max_acceptable_cte_m``;
* **done**: after the last waypoint (unless ``loop``), holding the last leg's line.

Waypoint reached: inside the proximity circle; or, in a lead turn, past the corner's
bisector (:mod:`guidance.lead_turns`); or, outside a planned turn, past its "finish line"
(the normal to the leg through it, ``along-track >= leg length``). The last test keeps a
waypoint that the aircraft cannot enter from being circled: with a 20 m circle and a turn
radius near 40 m, a pure pursuit of a waypoint close abeam orbits it forever.

A short leg (:meth:`guidance.route.Route.is_short`: the turns at its two corners do not
both fit on it) cannot be flown as a line: when it becomes active the guidance plans the
turn straight onto the line of the leg after it, and reaches the short leg's end on the way
(inside its circle, or once flying along the next line past its start).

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

from guidance.angles import wrap_pi
from guidance.cross_track import Leg
from guidance.lead_turns import LeadTurns
from guidance.references import GuidanceReference, NavState, Phase, ReachEvent
from guidance.route import OnRoute, Route
from guidance.settings import GuidanceSettings
from guidance.smoother import ReferenceSmoother
from guidance.turn_execution import TurnExecution
from guidance.turns import (TurnModel, TurnPlan, TurnStart, heading_for_course, plan_turn,
                            revise_turn)

# the records are :mod:`guidance.references`'; importers of this module keep them here
__all__ = ["GuidanceReference", "NavState", "Phase", "ReachEvent", "WaypointGuidance"]


class WaypointGuidance(OnRoute):
    """The paper's waypoint guidance over a mission in the local frame.

    Parameters
    ----------
    mission : Mission or sequence of (north_m, east_m, altitude_m)
        The waypoints; a :class:`guidance.mission_files.Mission` or its points.
    settings : GuidanceSettings, optional
        Parameters; the defaults when omitted.
    loop : bool, optional
        After the last waypoint, fly back to the first and repeat (persistent monitoring).

    Attributes
    ----------
    route : Route
        The mission's points and legs.
    lead_turns : LeadTurns
        The lead turn at the target's corner and the delays learnt.
    reach_events : list of ReachEvent
        Waypoints reached, in order.

    Raises
    ------
    ValueError
        Fewer than two waypoints, or a leg shorter than the proximity radius (including the
        closing leg when looping).
    """

    def __init__(self, mission, settings: GuidanceSettings | None = None, *,
                 loop: bool = False) -> None:
        settings = settings if settings is not None else GuidanceSettings()
        self.route = Route.of(mission, settings.proximity_radius_m, loop=loop)
        self.settings = settings
        self._smoother = ReferenceSmoother(settings)
        self.lead_turns = LeadTurns(self.route, self._smoother, settings)
        self._configure(settings)
        self.reset()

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
        self.lead_turns.configure(settings)
        self._configure(settings)

    def check_settings(self, settings: GuidanceSettings) -> None:
        """Raise ValueError if this flight cannot take ``settings`` (see :meth:`retune`)."""
        if settings.guidance_period_s != self.settings.guidance_period_s:
            raise ValueError(f"guidance_period_s cannot change in flight "
                             f"({self.settings.guidance_period_s} s)")
        self.route.check_legs(settings.proximity_radius_m)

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
        self.lead_turns.reset()
        self._lap = 0
        self._phase = Phase.APPROACH
        self._wind_north = self._wind_east = 0.0
        self.reach_events: list[ReachEvent] = []

    @property
    def wind_estimate_mps(self) -> tuple[float, float]:
        """Filtered wind estimate ``(north, east)``, m/s (zero without wind correction)."""
        return self._wind_north, self._wind_east

    @property
    def lead_delays_s(self) -> dict[int, float]:
        """The lead turns' delays learnt so far, s, by turn angle (45, 90, 135 deg); a class
        not in it is flown with ``lead_delay_s``."""
        return self.lead_turns.delays_s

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
            self.lead_turns.aim(0, self._leg.course_rad)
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
        self.lead_turns.clear()
        self._phase = Phase.APPROACH
        self._target, self._leg_index, self._track_index = target, -1, -1
        point = self.points[target]
        if math.hypot(point[0] - nav.north_m, point[1] - nav.east_m) > self._radius:
            self._leg = self._track = Leg(nav.north_m, nav.east_m, point[0], point[1])
            self.lead_turns.aim(target, self._leg.course_rad)
        else:  # inside its circle already: reached now, on to the leg after it
            if target > 0:  # the line held if it is the last waypoint
                self._leg = self._track = self.legs[target - 1]
                self._leg_index = self._track_index = target - 1
            else:  # the course flown to it is the aircraft's own (see _reach)
                self._leg = None
            self._reach(nav.north_m, nav.east_m, nav.heading_rad, passed=False)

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
        self.lead_turns.aim(self._target, self._leg.course_rad)
        previous_track = self._track_index
        # a short leg cannot be flown as a line: turn straight onto the next leg's line,
        # and take this leg's end on the way
        self._short = self.route.is_short(self._leg_index, course_in, self._turn_radius)
        self._track_index = (self.route.next_leg(self._leg_index) if self._short
                             else self._leg_index)
        self._track = self.legs[self._track_index]
        if self.lead_turns.end_corner():  # reached during its lead turn, which goes on
            return  # onto this line
        if self._track_index == previous_track:
            return  # already on (or turning onto) this line: a short leg's end was reached
        self._phase = Phase.TURN
        self.lead_turns.drop_landing()
        self._plan_turn(north, east, heading)

    def _turn_model(self) -> TurnModel:
        """The model of the turns planned at a circle: the aircraft behind the reference by
        ``heading_lag_s``."""
        return TurnModel.of_smoother(self._smoother, self._wind_north, self._wind_east,
                                     self.settings.heading_lag_s)

    def _plan_turn(self, north: float, east: float, heading: float) -> None:
        """Plan the turn onto the tracked line from the smoother's state now."""
        smoother = self._smoother
        start = TurnStart(north, east, smoother.heading_rad, smoother.turn_rate_radps, heading)
        plan = plan_turn(start, self._track, self._turn_model(), 0.5 * self._zone,
                         self._track.length_m - self._radius)
        self._turn = TurnExecution(plan, smoother.heading_rad) if plan is not None else None
        self._turn_line = self._track

    def _revise_turn(self, north: float, east: float, heading: float) -> None:
        """Re-solve the first turn of the plan being flown from the state now."""
        smoother = self._smoother
        direction, left = self._turn.first_turn_left
        start = TurnStart(north, east, smoother.heading_rad, smoother.turn_rate_radps, heading)
        plan = revise_turn(start, self._turn_line, self._turn_model(), 0.5 * self._zone,
                           direction, left)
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
        speed = getattr(nav, "airspeed_mps", None) or self._smoother.airspeed_mps
        if self.settings.wind_correction:
            self._estimate_wind(v_north, v_east, heading, speed)
        if self._phase is not Phase.DONE:
            self._check_reached(north, east, heading, flown)
        self.lead_turns.measure(north, east)
        if (self.lead_turns.line is not None and self._turn is None and not self._short
                and self._phase is not Phase.DONE):
            self._start_lead_turn(north, east, heading, ground_speed)
        planned, to_go = self._fly_turn(north, east, heading)
        cte, course = self._course(north, east)
        if (not planned and self._phase is Phase.TURN
                and abs(wrap_pi(course - flown)) < self._exit_tol):
            self._phase = Phase.STRAIGHT
        return self._references(course, speed, to_go, cte)

    def _estimate_wind(self, v_north: float, v_east: float, heading: float,
                       speed: float) -> None:
        """Filter the wind, ground velocity less air velocity (``wind_correction``)."""
        alpha = self._wind_alpha
        self._wind_north += alpha * (v_north - speed * math.cos(heading) - self._wind_north)
        self._wind_east += alpha * (v_east - speed * math.sin(heading) - self._wind_east)

    def _check_reached(self, north: float, east: float, heading: float, flown: float) -> None:
        """Reach the target if the aircraft is inside its circle or past it (module
        docstring); ``flown`` is the ground course."""
        end = self.points[self._target]
        inside = math.hypot(end[0] - north, end[1] - east) <= self._radius
        if self.lead_turns.corner:  # past the corner's bisector, the middle of its lead turn
            line = self.legs[self.lead_turns.line]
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

    def _start_lead_turn(self, north: float, east: float, heading: float,
                         ground_speed: float) -> None:
        """Start the turn at the target's lead point if it is due now."""
        plan = self.lead_turns.start(north, east, heading, ground_speed, self._track,
                                     (self._wind_north, self._wind_east))
        if plan is not None:
            self._turn = TurnExecution(plan, self._smoother.heading_rad, lead=True)
            self._turn_line = self.legs[self.lead_turns.line]
            self._phase = Phase.TURN

    def _fly_turn(self, north: float, east: float,
                  heading: float) -> tuple[bool, float | None]:
        """Revise the planned turn if due and take its next sweep; ``(planned, to_go)``:
        whether a planned turn was in hand this period, and the angle the smoother still
        has to turn (None when none, or the turn just ended)."""
        if self._turn is not None and self._turn.due_for_revision:
            self._revise_turn(north, east, heading)
        planned = self._turn is not None
        to_go = None
        if planned:
            to_go = self._turn.to_go(self._smoother.heading_rad)
            if to_go is None:  # the planned turn is over
                if self._turn.lead:
                    self.lead_turns.turn_ended()
                self._turn = None
                self._phase = Phase.STRAIGHT
                if self.lead_turns.corner:  # a lead turn that ended short of its bisector
                    end = self.points[self._target]
                    self._reach(north, east, heading, passed=math.hypot(
                        end[0] - north, end[1] - east) > self._radius)
        return planned, to_go

    def _course(self, north: float, east: float) -> tuple[float, float]:
        """The cross-track error from the tracked line and the commanded course (module
        docstring), ``(cte_m, course_rad)``."""
        track = self._track
        cte = track.cross_track_m(north, east)
        course = track.course_rad
        if cte > self._zone or cte < -self._zone:
            course -= self._chi_inf * (2.0 / math.pi) * math.atan(self._k_atan * cte)
        return cte, course

    def _references(self, course: float, speed: float, to_go: float | None,
                    cte: float) -> GuidanceReference:
        """Step the smoother toward the heading that makes ``course`` good, and give its
        references."""
        smoother = self._smoother
        wind_n, wind_e = self._wind_north, self._wind_east
        heading_cmd = (heading_for_course(course, wind_n, wind_e, speed) if wind_n or wind_e
                       else course)
        smoother.step(self.settings.airspeed_mps, self.points[self._target][2], heading_cmd,
                      to_go)
        self.lead_turns.follow()  # the planned turn, then straight on its final heading
        self._steps += 1
        return GuidanceReference(smoother.airspeed_mps, smoother.altitude_m,
                                 smoother.heading_rad, smoother.turn_rate_radps,
                                 self._track_index, self._target, cte, self._phase)
