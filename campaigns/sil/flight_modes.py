"""Flight modes of a commanded flight: the mission, or a circle (loiter, return, reposition).

A flight that a ground station may command is guided by a :class:`Navigator` instead of the
mission's :class:`guidance.waypoints.WaypointGuidance` alone. Until a command comes, the
navigator's update *is* the mission guidance's update, so such a flight flies exactly as
one without it. The modes (what a ground station calls them in parentheses; the MAVLink
numbers live in :mod:`campaigns.telemetry.modes`):

* ``AUTO`` (mission): the mission's waypoints, in order;
* ``LOITER``: circle the point where the aircraft was when the mode was entered, at the
  altitude reference then;
* ``RTL`` (return to launch): fly to home and circle it;
* ``GUIDED``: fly to a point a ground station gave (``MAV_CMD_DO_REPOSITION``) and circle it.

The circles are :class:`guidance.loiter.LoiterGuidance`, started from the references of
the guidance flown until then (no jump for the heading loop). Back in ``AUTO`` the mission
resumes toward its current waypoint (or one a ground station chose), flying a line from
where the aircraft is, as the first approach is flown.

Settings changed in flight (:meth:`Navigator.retune`) apply from the next guidance step
to the mission guidance, the circle and the heading loop alike; a change that one of them
refuses (a proximity radius longer than a leg, a circle tighter than the turn-rate limit
allows, an unreachable turn rate) is refused as a whole and nothing changes.
"""

from __future__ import annotations

import dataclasses
import math
from enum import Enum

from guidance.loiter import LoiterGuidance, min_loiter_radius_m
from guidance.mission_files import MAX_RANGE_M
from guidance.settings import GuidanceSettings, SettingsError
from guidance.waypoints import GuidanceReference, NavState, Phase

__all__ = ["ALTITUDE_RANGE_M", "DEFAULT_LOITER_RADIUS_M", "MAX_LOITER_RADIUS_M",
           "FlightMode", "Navigator", "check_loiter_radius", "settings_with"]

#: Radius of the circles flown unless told otherwise, m (ArduPlane's WP_LOITER_RAD default).
DEFAULT_LOITER_RADIUS_M = 60.0
#: Largest loiter radius, m.
MAX_LOITER_RADIUS_M = 1000.0
#: Altitudes a reposition may ask for, m above home.
ALTITUDE_RANGE_M = (20.0, 1000.0)


class FlightMode(Enum):
    """What the navigator flies."""

    AUTO = "auto"
    LOITER = "loiter"
    RTL = "rtl"
    GUIDED = "guided"


class Navigator:
    """The guidance of a commanded flight (module docstring).

    Parameters
    ----------
    guidance : guidance.waypoints.WaypointGuidance
        The mission guidance of the flight (its reach events are the flight's).
    heading : guidance.heading_loop.HeadingLoop
        The flight's heading loop (retuned with the guidance).
    loiter_radius_m : float, optional
        Radius of the circles, m.
    """

    def __init__(self, guidance, heading, loiter_radius_m: float = DEFAULT_LOITER_RADIUS_M
                 ) -> None:
        self.guidance = guidance
        self.heading = heading
        self.settings: GuidanceSettings = guidance.settings
        check_loiter_radius(self.settings, loiter_radius_m)
        self.loiter_radius_m = float(loiter_radius_m)
        self.mode = FlightMode.AUTO
        self.loiter: LoiterGuidance | None = None
        self.last_nav: NavState | None = None
        self.last_reference: GuidanceReference | None = None
        self.stop_requested = False
        self._resume_target: int | None = None

    # --- the SIL loop's side ------------------------------------------------------------
    @property
    def reach_events(self):
        """Waypoints reached so far (the mission guidance's)."""
        return self.guidance.reach_events

    @property
    def bank_ref_rad(self) -> float | None:
        """The bank reference of a mission guidance that gives its own (the path-following
        laws of :mod:`guidance.laws`) while it flies (``AUTO``); None when the heading loop
        makes ``phi_ref`` (the paper's guidance, and every circle)."""
        if self.mode is FlightMode.AUTO:
            return getattr(self.guidance, "bank_ref_rad", None)
        return None

    def update(self, nav) -> GuidanceReference:
        """One guidance period in the present mode; a stop requested by :meth:`stop`
        gives a reference in phase ``DONE``, which ends the flight."""
        if self.mode is FlightMode.AUTO:
            reference = self.guidance.update(nav)
        else:
            reference = self.loiter.update(nav)
        if self.stop_requested:
            reference = GuidanceReference(
                reference.u_ref_mps, reference.h_ref_m, reference.psi_ref_rad,
                reference.turn_rate_ref_radps, reference.leg, reference.target,
                reference.cross_track_m, Phase.DONE)
        self.last_nav, self.last_reference = nav, reference
        return reference

    # --- what a ground station sees -----------------------------------------------------
    @property
    def target(self) -> int:
        """Waypoint the mission flies to, or will resume toward (index into the mission)."""
        if self._resume_target is not None:
            return self._resume_target
        return self.guidance.target

    @property
    def mission_done(self) -> bool:
        """The mission's last waypoint has been reached."""
        return self.guidance.done

    def goal(self) -> tuple[float, float]:
        """``(north, east)`` of where the aircraft is going: the target waypoint in
        ``AUTO``, the circle's centre otherwise, m."""
        if self.mode is FlightMode.AUTO or self.loiter is None:
            point = self.guidance.points[self.target]
            return point[0], point[1]
        return self.loiter.center_north_m, self.loiter.center_east_m

    def loiter_center(self) -> tuple[float, float, float, float] | None:
        """``(north, east, altitude, radius)`` of the circle flown, or None in ``AUTO``."""
        if self.mode is FlightMode.AUTO or self.loiter is None:
            return None
        loiter = self.loiter
        return loiter.center_north_m, loiter.center_east_m, loiter.altitude_m, loiter.radius_m

    # --- commands -----------------------------------------------------------------------
    def _require_flight(self) -> NavState:
        if self.last_nav is None:
            raise RuntimeError("the flight has not started")
        return self.last_nav

    def _wind(self) -> tuple[float, float]:
        if self.mode is FlightMode.AUTO or self.loiter is None:
            return self.guidance.wind_estimate_mps
        return self.loiter.wind_estimate_mps

    def _circle(self, mode: FlightMode, north_m: float, east_m: float, altitude_m: float,
                radius_m: float | None = None, clockwise: bool = True) -> None:
        radius = self.loiter_radius_m if radius_m is None else float(radius_m)
        loiter = LoiterGuidance(self.settings, north_m, east_m, altitude_m, radius,
                                clockwise=clockwise)
        loiter.start(self.last_reference, self._wind())
        if self.mode is FlightMode.AUTO:
            bank = self.bank_ref_rad
            if bank is not None:  # the heading loop takes over from the law's bank
                self.heading.reset(bank)
            self._resume_target = self.guidance.target
        self.loiter, self.mode = loiter, mode

    def loiter_here(self) -> None:
        """``LOITER``: circle the aircraft's present position at the altitude reference."""
        nav = self._require_flight()
        self._circle(FlightMode.LOITER, nav.north_m, nav.east_m, self.last_reference.h_ref_m)

    def return_home(self) -> None:
        """``RTL``: fly to home (the local frame's origin) and circle it at the altitude
        reference."""
        self._require_flight()
        self._circle(FlightMode.RTL, 0.0, 0.0, self.last_reference.h_ref_m)

    def reposition(self, north_m: float, east_m: float, altitude_m: float | None = None,
                   radius_m: float | None = None, clockwise: bool = True,
                   mode: FlightMode = FlightMode.GUIDED) -> None:
        """``GUIDED`` (or ``mode``): fly to ``(north_m, east_m)`` and circle it at
        ``altitude_m`` above home (the altitude reference when None), with ``radius_m``
        (the loiter radius when None).

        Raises
        ------
        ValueError
            The point is not finite or farther than the mission frame reaches, the altitude
            outside :data:`ALTITUDE_RANGE_M`, or the radius too small.
        """
        self._require_flight()
        if not (math.isfinite(north_m) and math.isfinite(east_m)):
            raise ValueError("the point is not a finite position")
        if math.hypot(north_m, east_m) > MAX_RANGE_M:
            raise ValueError(f"the point is {math.hypot(north_m, east_m) / 1000:.1f} km from "
                             f"home; the flight is limited to {MAX_RANGE_M / 1000:.0f} km")
        if altitude_m is None:
            altitude_m = self.last_reference.h_ref_m
        low, high = ALTITUDE_RANGE_M
        if not (math.isfinite(altitude_m) and low <= altitude_m <= high):
            raise ValueError(f"altitude {altitude_m!r} m is outside [{low:g}, {high:g}] m "
                             "above home")
        if radius_m is not None:
            check_loiter_radius(self.settings, radius_m)
        if mode is FlightMode.AUTO:
            raise ValueError("a reposition circles a point: not in AUTO")
        self._circle(mode, north_m, east_m, altitude_m, radius_m, clockwise)

    def resume(self, target: int | None = None) -> None:
        """``AUTO``: fly the mission on toward ``target`` (the waypoint it was flying to
        when it was left, when None), a line from where the aircraft is.

        Raises
        ------
        IndexError
            ``target`` is not a waypoint of the mission.
        """
        nav = self._require_flight()
        if target is None:
            target = self.target
        if not 0 <= target < len(self.guidance.points):
            raise IndexError(f"waypoint {target} is not in 0..{len(self.guidance.points) - 1}")
        if hasattr(self.guidance, "bank_ref_rad"):  # a law with its own bank: after a
            # circle it starts from the heading loop's, in AUTO it keeps its own
            self.guidance.resume(nav, target, self.last_reference, self._wind(),
                                 bank_rad=None if self.mode is FlightMode.AUTO
                                 else self.heading.phi_ref_rad)
        else:
            self.guidance.resume(nav, target, self.last_reference, self._wind())
        self.mode, self.loiter, self._resume_target = FlightMode.AUTO, None, None

    def set_target(self, target: int) -> None:
        """Jump to waypoint ``target``: flown now in ``AUTO``, next time ``AUTO`` resumes in
        the other modes.

        Raises
        ------
        IndexError
            ``target`` is not a waypoint of the mission.
        """
        if not 0 <= target < len(self.guidance.points):
            raise IndexError(f"waypoint {target} is not in 0..{len(self.guidance.points) - 1}")
        if self.mode is FlightMode.AUTO:
            self.resume(target)
        else:
            self._resume_target = target

    def stop(self) -> None:
        """End the flight at the next guidance step."""
        self.stop_requested = True

    # --- settings -----------------------------------------------------------------------
    def check(self, settings: GuidanceSettings, loiter_radius_m: float | None = None) -> None:
        """Raise ValueError (one line) if the flight cannot take ``settings`` (and
        ``loiter_radius_m``); changes nothing."""
        radius = self.loiter_radius_m if loiter_radius_m is None else loiter_radius_m
        self.guidance.check_settings(settings)
        check_loiter_radius(settings, radius)
        if self.loiter is not None:
            check_loiter_radius(settings, self.loiter.radius_m)

    def retune(self, settings: GuidanceSettings, loiter_radius_m: float | None = None) -> None:
        """Fly with ``settings`` (and circles of ``loiter_radius_m`` from the next one on)
        from the next guidance step.

        Raises
        ------
        ValueError
            As :meth:`check`; nothing is changed then.
        """
        self.check(settings, loiter_radius_m)
        self.guidance.retune(settings)
        if self.loiter is not None:
            self.loiter.retune(settings)
        self.heading.retune(settings)
        self.settings = settings
        if loiter_radius_m is not None:
            self.loiter_radius_m = float(loiter_radius_m)


def check_loiter_radius(settings: GuidanceSettings, radius_m: float) -> None:
    """Raise ValueError (one line) if circles of ``radius_m`` cannot be flown with
    ``settings``: tighter than the turn-rate limit allows, or wider than
    :data:`MAX_LOITER_RADIUS_M`."""
    smallest = min_loiter_radius_m(settings)
    if not (math.isfinite(radius_m) and smallest <= radius_m <= MAX_LOITER_RADIUS_M):
        raise ValueError(f"loiter_radius_m {radius_m:g} m is outside [{smallest:.1f}, "
                         f"{MAX_LOITER_RADIUS_M:g}] m (turn_rate_limit_dps "
                         f"{settings.turn_rate_limit_dps:g} deg/s at airspeed_mps "
                         f"{settings.airspeed_mps:g} m/s)")


def settings_with(settings: GuidanceSettings, **changes) -> GuidanceSettings:
    """``settings`` with ``changes`` (field names), or ValueError with the one-line reason
    the combination is not valid (e.g. a turn rate the bank limit cannot reach)."""
    try:
        return dataclasses.replace(settings, **changes)
    except SettingsError as error:
        raise ValueError(str(error)) from None
