"""Waypoint missions flown by a path-following law (L1 or NPFG) instead of the paper's logic.

:class:`PathFollowingGuidance` keeps the paper's legs and waypoint switching
(:class:`guidance.waypoints.WaypointGuidance`): the approach from where it is engaged to
the first waypoint, then leg ``i`` from waypoint ``i`` to ``i + 1`` until ``i + 1`` is
reached, then the next leg, until the last waypoint (or round again when looping). What
differs is how the line is flown and when a waypoint counts as reached:

* the law (:class:`guidance.path_following.l1.L1Law`,
  :class:`guidance.path_following.npfg.NPFGLaw`) turns the aircraft's state and the
  active leg's line into a lateral acceleration ``a``; there is no turn planning, no lead
  turn, no no-correction zone and no special case for legs shorter than a turn diameter:
  at a corner the law simply follows the next line from where the switch left the
  aircraft;
* waypoint acceptance is the autopilot's own: inside the law's acceptance radius, or (L1,
  ArduPlane) past the finish line, the perpendicular to the leg through the waypoint. A
  law without a finish line (NPFG, PX4) that passes a waypoint outside its radius flies to
  it directly (the path becomes the line from the aircraft to the waypoint) until it is
  inside.

The references for the autopilot are the paper's: ``u_ref`` the cruise airspeed and
``h_ref`` the target waypoint's altitude, both rate-limited as the paper's smoother limits
them (``airspeed_rate_limit_mps2``, ``climb_rate_limit_mps``), and the bank reference

    phi_ref = atan(a / g),

limited to ``|phi_ref| <= bank_limit_deg`` and ``|dphi_ref / dt| <= bank_rate_limit_dps``,
the limits of the paper's heading loop (:class:`guidance.heading_loop.HeadingLoop`), so the
unchanged autopilot sees references of the same class from every law. The heading
reference logged is the law's course reference, the turn rate ``g tan(phi_ref) / V``.

Phases, for the metrics (the CTE counts on straights): ``approach`` to the first waypoint;
``turn`` from each switch until the ground course is within ``turn_exit_tolerance_deg`` of
the leg's course (the paper's rule for a turn without a plan); ``straight`` after that;
``done`` after the last waypoint, holding the last leg's line. The wind estimate, which
NPFG needs, is the paper guidance's quantity, ground velocity less air velocity, through a
first-order filter of time constant ``wind_filter_time_constant_s`` (discretised exactly,
``alpha = 1 - exp(-dt / tau)``).

In a flight a ground station commands (:class:`campaigns.sil.flight_modes.Navigator`) the law
flies the mission (``AUTO``) and the loiter guidance with the heading loop flies the
circles: :meth:`resume`, :meth:`retune` and :meth:`check_settings` are the waypoint
guidance's, and :attr:`bank_ref_rad` tells the SIL loop to fly this guidance's own bank.

A waypoint that the law cannot reach (the aircraft orbits it, its turn radius larger than
the acceptance radius) would hold the flight until its time cap: after the heading has
turned ``max_turns_per_waypoint`` full turns, net, toward one waypoint, :meth:`update`
raises :class:`WaypointUnreachable`, and a campaign records the run as failed with that
reason.
"""

from __future__ import annotations

import math

from aircraft.earth import GRAVITY_MPS2
from guidance.angles import wrap_pi
from guidance.cross_track import Leg
from guidance.path_following.paths import LinePath
from guidance.path_following.state import PathFollowingLaw, VehicleState
from guidance.references import GuidanceReference, Phase, ReachEvent
from guidance.route import OnRoute, Route
from guidance.settings import GuidanceSettings

__all__ = ["PathFollowingGuidance", "WaypointUnreachable"]

#: Net heading change toward one waypoint after which it is declared unreachable, turns.
MAX_TURNS_PER_WAYPOINT = 3.0


class WaypointUnreachable(RuntimeError):
    """The aircraft circles a waypoint without ever meeting its acceptance test."""


class PathFollowingGuidance(OnRoute):
    """A mission flown by a path-following law (module docstring).

    Parameters
    ----------
    mission : Mission or sequence of (north_m, east_m, altitude_m)
        The waypoints.
    law : PathFollowingLaw
        The lateral law and its waypoint acceptance (L1Law, NPFGLaw).
    settings : GuidanceSettings, optional
        Airspeed, rate limits, bank limits, turn-exit tolerance, wind filter, period.
    loop : bool, optional
        After the last waypoint fly back to the first and repeat.
    max_turns_per_waypoint : float, optional
        See :class:`WaypointUnreachable`.

    Attributes
    ----------
    phi_ref_rad : float
        The bank reference of the last :meth:`update`, rad.
    reach_events : list of ReachEvent
        Waypoints reached, in order.
    last_command : LateralCommand or None
        The law's output of the last :meth:`update` (acceleration, course reference,
        feasibility).

    Raises
    ------
    ValueError
        Fewer than two waypoints, or a leg shorter than the proximity radius (the paper's
        guidance refuses the same missions).
    """

    def __init__(self, mission, law: PathFollowingLaw, settings: GuidanceSettings | None = None, *,
                 loop: bool = False,
                 max_turns_per_waypoint: float = MAX_TURNS_PER_WAYPOINT) -> None:
        self.settings = settings = settings if settings is not None else GuidanceSettings()
        self.law = law
        self.route = Route.of(mission, settings.proximity_radius_m, loop=loop)
        self._configure(settings)
        self._max_turn_rad = 2.0 * math.pi * max_turns_per_waypoint
        self._started = False
        self._steps = 0
        self._target = 0
        self._leg_index = -1
        self._leg: Leg | None = None
        self._lap = 0
        self._phase = Phase.APPROACH
        self._direct = False  # flying straight to a passed waypoint (no finish line)
        self._turned = 0.0  # net heading change since the target became active, rad
        self._last_heading: float | None = None
        self._wind_north = self._wind_east = 0.0
        self._u_ref = settings.airspeed_mps
        self._h_ref = 0.0
        self.phi_ref_rad = 0.0
        self.last_command = None
        self.reach_events: list[ReachEvent] = []

    def _configure(self, settings: GuidanceSettings) -> None:
        """Cache the constants of the update as floats."""
        self._dt = settings.guidance_period_s
        self._du = settings.airspeed_rate_limit_mps2 * self._dt
        self._dh = settings.climb_rate_limit_mps * self._dt
        self._bank_max = math.radians(settings.bank_limit_deg)
        self._bank_step = math.radians(settings.bank_rate_limit_dps) * self._dt
        self._exit_tol = math.radians(settings.turn_exit_tolerance_deg)
        self._wind_alpha = 1.0 - math.exp(-self._dt / settings.wind_filter_time_constant_s)

    def check_settings(self, settings: GuidanceSettings) -> None:
        """Raise ValueError if this flight cannot take ``settings``: the guidance period
        changes, or a leg is shorter than the new proximity radius."""
        if settings.guidance_period_s != self.settings.guidance_period_s:
            raise ValueError(f"guidance_period_s cannot change in flight "
                             f"({self.settings.guidance_period_s} s)")
        self.route.check_legs(settings.proximity_radius_m)

    def retune(self, settings: GuidanceSettings) -> None:
        """Fly with ``settings`` from the next :meth:`update` on (a parameter changed in
        flight), keeping the target, the leg, the references and the wind estimate; L1's
        ``WP_RADIUS`` follows the proximity radius.

        Raises
        ------
        ValueError
            As :meth:`check_settings`; nothing is changed then.
        """
        self.check_settings(settings)
        self.settings = settings
        self._configure(settings)
        if hasattr(self.law, "waypoint_radius_m"):
            self.law.waypoint_radius_m = float(settings.proximity_radius_m)

    def resume(self, nav, target: int, reference: GuidanceReference | None = None,
               wind_mps: tuple[float, float] | None = None,
               bank_rad: float | None = None) -> None:
        """Fly from where the aircraft is straight to waypoint ``target``, then on along the
        mission (after a loiter, or a jump to a waypoint), as the first approach is flown.

        ``reference`` (the guidance flown until now) carries the airspeed and altitude
        references over, ``wind_mps`` the wind estimate, ``bank_rad`` the bank reference
        (the heading loop's, after a circle), so the autopilot sees no jump; reach events
        and laps are kept.

        Raises
        ------
        IndexError
            ``target`` is not a waypoint index.
        """
        if not 0 <= target < len(self.points):
            raise IndexError(f"waypoint {target} is not in 0..{len(self.points) - 1}")
        self._started = True
        if reference is not None:
            self._u_ref, self._h_ref = reference.u_ref_mps, reference.h_ref_m
        else:
            self._u_ref, self._h_ref = self.settings.airspeed_mps, float(nav.altitude_m)
        if wind_mps is not None:
            self._wind_north, self._wind_east = float(wind_mps[0]), float(wind_mps[1])
        if bank_rad is not None:
            self.phi_ref_rad = float(bank_rad)
        self._phase = Phase.APPROACH
        self._target, self._leg_index = target, -1
        self._turned, self._direct = 0.0, False
        point = self.points[target]
        if math.hypot(point[0] - nav.north_m, point[1] - nav.east_m) > 0.0:
            self._leg = Leg(nav.north_m, nav.east_m, point[0], point[1])
        elif target > 0:
            self._leg = self.legs[target - 1]
        # inside its acceptance already: reached at the next update

    @property
    def wind_estimate_mps(self) -> tuple[float, float]:
        """Filtered wind estimate ``(north, east)``, m/s."""
        return self._wind_north, self._wind_east

    @property
    def bank_ref_rad(self) -> float:
        """The bank reference this guidance gives itself (:attr:`phi_ref_rad`): the SIL loop
        flies it instead of the heading loop's (the paper's guidance has none)."""
        return self.phi_ref_rad

    @property
    def lead_delays_s(self) -> dict[int, float]:
        """Empty: no lead turns (the paper guidance's learnt delays)."""
        return {}

    def _start(self, nav) -> None:
        self._started = True
        self._h_ref = float(nav.altitude_m)
        first = self.points[0]
        self._leg = Leg(nav.north_m, nav.east_m, first[0], first[1]) if math.hypot(
            first[0] - nav.north_m, first[1] - nav.east_m) > 0.0 else self.legs[0]

    def _reach(self, north: float, east: float, passed: bool) -> None:
        """Record the target as reached and make the next leg active."""
        target = self._target
        point = self.points[target]
        self.reach_events.append(ReachEvent(
            target, self._lap, self._steps * self._dt,
            math.hypot(point[0] - north, point[1] - east), passed))
        self._turned, self._direct = 0.0, False
        count = len(self.points)
        if target + 1 < count:
            self._leg_index, self._target = target, target + 1
        elif self.loop:
            self._leg_index, self._target = count - 1, 0
        else:
            self._phase = Phase.DONE
            return
        if self._target == 0:
            self._lap += 1
        self._leg = self.legs[self._leg_index]
        self._phase = Phase.TURN

    def _accepted(self, north: float, east: float, ground_speed: float) -> None:
        """The autopilot's acceptance test on the target, repeated while the next one is
        also met at once (a waypoint inside the radius of the one before)."""
        while self._phase is not Phase.DONE:
            end = self.points[self._target]
            distance = math.hypot(end[0] - north, end[1] - east)
            leg = self._leg
            past = leg.along_track_m(north, east) >= leg.length_m
            if distance <= self.law.acceptance_radius_m(ground_speed):
                self._reach(north, east, passed=False)
            elif past and self.law.finish_line:
                self._reach(north, east, passed=True)
            else:
                if past:
                    self._direct = True  # passed outside the radius: fly to it
                return

    def update(self, nav) -> GuidanceReference:
        """One guidance period; the bank reference is left in :attr:`phi_ref_rad`.

        Parameters
        ----------
        nav : NavState
            Or any object with its attributes (``airspeed_mps`` may be missing).

        Raises
        ------
        WaypointUnreachable
            The heading has turned ``max_turns_per_waypoint`` net turns toward one
            waypoint.
        """
        north, east = nav.north_m, nav.east_m
        v_north, v_east, heading = nav.v_north_mps, nav.v_east_mps, nav.heading_rad
        ground_speed = math.hypot(v_north, v_east)
        flown = math.atan2(v_east, v_north) if ground_speed > 1.0 else heading
        settings = self.settings
        if not self._started:
            self._start(nav)
        speed = getattr(nav, "airspeed_mps", None) or settings.airspeed_mps
        if settings.wind_correction:
            alpha = self._wind_alpha
            self._wind_north += alpha * (v_north - speed * math.cos(heading) - self._wind_north)
            self._wind_east += alpha * (v_east - speed * math.sin(heading) - self._wind_east)

        self._accepted(north, east, ground_speed)
        if self._phase is not Phase.DONE:
            if self._last_heading is not None:
                self._turned += wrap_pi(heading - self._last_heading)
            if abs(self._turned) > self._max_turn_rad:
                raise WaypointUnreachable(
                    f"waypoint {self._target} not reached after "
                    f"{abs(self._turned) / (2.0 * math.pi):.1f} turns around it "
                    f"({self.law.name}, acceptance radius "
                    f"{self.law.acceptance_radius_m(ground_speed):.1f} m)")
        self._last_heading = heading

        leg = self._leg
        if self._direct:
            end = self.points[self._target]
            path = LinePath(Leg(north, east, end[0], end[1]))
        else:
            path = LinePath(leg)
        state = VehicleState(north, east, v_north, v_east, heading, speed,
                             self._wind_north, self._wind_east)
        command = self.law.command(path, state)
        self.last_command = command
        cte = leg.cross_track_m(north, east)
        if self._phase is Phase.TURN and abs(wrap_pi(leg.course_rad - flown)) < self._exit_tol:
            self._phase = Phase.STRAIGHT

        # references: airspeed and altitude rate-limited, bank from the acceleration
        du = settings.airspeed_mps - self._u_ref
        self._u_ref += du if -self._du <= du <= self._du else math.copysign(self._du, du)
        dh = self.points[self._target][2] - self._h_ref
        self._h_ref += dh if -self._dh <= dh <= self._dh else math.copysign(self._dh, dh)
        bank = math.atan(command.acceleration_mps2 / GRAVITY_MPS2)
        bank = max(-self._bank_max, min(self._bank_max, bank))
        step = max(-self._bank_step, min(self._bank_step, bank - self.phi_ref_rad))
        self.phi_ref_rad += step
        self._steps += 1
        return GuidanceReference(self._u_ref, self._h_ref, wrap_pi(command.course_ref_rad),
                                 GRAVITY_MPS2 * math.tan(self.phi_ref_rad) / speed,
                                 self._leg_index, self._target, cte, self._phase)
