"""Loiter guidance: fly to a point and circle it (return to launch, loiter, reposition).

The commanded course is the orbit vector field of Nelson, Barber, McLain and Beard (IEEE
T-RO 2007), the circular counterpart of the straight-line field the waypoint guidance
flies. With the aircraft at distance ``d`` from the centre, ``gamma`` the bearing of the
aircraft seen from the centre and ``lambda = +1`` for a clockwise circle (-1 counter-
clockwise), on a circle of radius ``R``:

    chi_c = gamma + lambda (pi / 2 + delta),   delta = atan(k (d - R) / R),

so far outside (``delta -> pi / 2``) the aircraft flies straight at the centre, on the
circle it flies the tangent, and inside it flies outward at ``pi / 2 - atan(k)`` off the
tangent. ``k`` (:data:`ORBIT_GAIN`) sets how sharply the field bends onto the circle.

The course becomes a heading through the wind triangle
(:func:`guidance.turns.heading_for_course`) and the same reference smoother as the
mission's makes it feasible (turn-rate and turn-acceleration limits). Flying the field
needs the course to turn at ``omega_ff = d(gamma)/dt = lambda V_g cos(delta) / d``
(``V_g`` the ground speed), ``V_g / R`` on the circle. The smoother's tracker is made for
a fixed target heading: chasing a turning one it would lag it by the braking curve's
``omega**2 / a_max``. So the loiter asks the tracker for the rate
``omega_ff + r(e)``, ``r(e)`` the tracker's own law on the error ``e`` between the
commanded and the reference heading (``min(sqrt(a_max |e|), |e| / T)``, signed), by
handing it the heading still to go that its law maps to that rate; the rate limits and
the turn-acceleration limit still apply. On the circle the reference then turns with it,
without a lag, and its rate is what the heading loop's bank feed-forward gets.

A circle is flyable when its turn rate ``V / R`` leaves a margin under the turn-rate
limit: the radius must be at least :data:`RADIUS_MARGIN` times the turn radius
``V / omega_max`` (48 m at 13.5 m/s and 20 deg/s).
"""

from __future__ import annotations

import math

from guidance.angles import wrap_pi
from guidance.settings import GuidanceSettings
from guidance.smoother import SETTLE_TIME_S, ReferenceSmoother
from guidance.turns import heading_for_course
from guidance.references import GuidanceReference, Phase

__all__ = ["ORBIT_GAIN", "RADIUS_MARGIN", "LoiterGuidance", "min_loiter_radius_m"]

#: Gain ``k`` of the orbit field (dimensionless): the course is 45 deg off the tangent at
#: ``d = R (1 + 1/k)``.
ORBIT_GAIN = 2.0
#: The circle's radius must be at least this many turn radii at the turn-rate limit.
RADIUS_MARGIN = 1.25


def min_loiter_radius_m(settings: GuidanceSettings) -> float:
    """Smallest loiter radius flown with ``settings``: :data:`RADIUS_MARGIN` times the
    turn radius at the turn-rate limit and cruise airspeed, m."""
    return RADIUS_MARGIN * settings.turn_radius_m


class LoiterGuidance:
    """Fly to a centre and circle it at a radius and an altitude.

    Parameters
    ----------
    settings : GuidanceSettings
        Airspeed, smoother limits, wind filter, guidance period.
    center_north_m, center_east_m : float
        Centre of the circle in the local frame, m.
    altitude_m : float
        Altitude above home, m.
    radius_m : float
        Radius of the circle, m; at least :func:`min_loiter_radius_m`.
    clockwise : bool, optional
        Direction of the circle seen from above; clockwise by default (as ArduPlane's and
        PX4's default loiter).

    Raises
    ------
    ValueError
        The radius is not finite or too small for the turn-rate limit.
    """

    def __init__(self, settings: GuidanceSettings, center_north_m: float,
                 center_east_m: float, altitude_m: float, radius_m: float, *,
                 clockwise: bool = True) -> None:
        self._check_radius(settings, radius_m)
        self.settings = settings
        self.center_north_m, self.center_east_m = float(center_north_m), float(center_east_m)
        self.altitude_m = float(altitude_m)
        self.radius_m = float(radius_m)
        self.clockwise = bool(clockwise)
        self._smoother = ReferenceSmoother(settings)
        self._configure(settings)
        self._started = False
        self._wind_north = self._wind_east = 0.0
        self._distance = math.inf

    @staticmethod
    def _check_radius(settings: GuidanceSettings, radius_m: float) -> None:
        smallest = min_loiter_radius_m(settings)
        if not (math.isfinite(radius_m) and radius_m >= smallest):
            raise ValueError(f"loiter radius {radius_m!r} m is below the {smallest:.1f} m "
                             f"that {settings.turn_rate_limit_dps:g} deg/s allows at "
                             f"{settings.airspeed_mps:g} m/s")

    def _configure(self, settings: GuidanceSettings) -> None:
        self._dt = settings.guidance_period_s
        self._wind_alpha = self._dt / (settings.wind_filter_time_constant_s + self._dt)
        self._rate_max = math.radians(settings.turn_rate_limit_dps)

    def retune(self, settings: GuidanceSettings) -> None:
        """Fly with ``settings`` from the next update on, keeping the circle and the
        references.

        Raises
        ------
        ValueError
            The radius is too small for the new limits, or the guidance period changes.
        """
        if settings.guidance_period_s != self.settings.guidance_period_s:
            raise ValueError(f"guidance_period_s cannot change in flight "
                             f"({self.settings.guidance_period_s} s)")
        self._check_radius(settings, self.radius_m)
        self.settings = settings
        self._smoother.retune(settings)
        self._configure(settings)

    def start(self, reference: GuidanceReference | None = None,
              wind_mps: tuple[float, float] = (0.0, 0.0)) -> None:
        """Continue the references from ``reference`` (the guidance flown until now) and
        the wind estimate from ``wind_mps`` (north, east); without a reference the first
        update starts them at the aircraft's heading and altitude."""
        if reference is not None:
            self._smoother.reset(reference.u_ref_mps, reference.h_ref_m,
                                 reference.psi_ref_rad, reference.turn_rate_ref_radps)
            self._started = True
        self._wind_north, self._wind_east = float(wind_mps[0]), float(wind_mps[1])

    @property
    def wind_estimate_mps(self) -> tuple[float, float]:
        """Filtered wind estimate ``(north, east)``, m/s."""
        return self._wind_north, self._wind_east

    @property
    def distance_m(self) -> float:
        """Distance from the centre at the last update, m (inf before the first)."""
        return self._distance

    def _to_go(self, error_rad: float, feedforward_radps: float) -> float:
        """The heading still to go that makes the smoother's tracker turn at the
        feed-forward rate plus its own law on ``error_rad`` (module docstring)."""
        a_max = self._smoother.turn_acceleration_limit_radps2
        magnitude = abs(error_rad)
        rate = feedforward_radps + math.copysign(
            min(math.sqrt(a_max * magnitude), magnitude / SETTLE_TIME_S), error_rad)
        rate = max(-self._rate_max, min(self._rate_max, rate))
        # the tracker asks min(sqrt(a_max |to_go|), |to_go| / T): invert it for `rate`
        return math.copysign(max(abs(rate) * SETTLE_TIME_S, rate * rate / a_max), rate)

    def update(self, nav) -> GuidanceReference:
        """One guidance period; ``nav`` as for :meth:`WaypointGuidance.update`.

        The reference's ``cross_track_m`` is the radial error ``d - R`` (positive outside
        the circle), its ``leg`` and ``target`` are -1 and its phase ``Phase.LOITER``.
        """
        north, east = nav.north_m, nav.east_m
        v_north, v_east, heading = nav.v_north_mps, nav.v_east_mps, nav.heading_rad
        smoother = self._smoother
        if not self._started:
            smoother.reset(self.settings.airspeed_mps, nav.altitude_m, heading)
            self._started = True
        speed = getattr(nav, "airspeed_mps", None) or smoother.airspeed_mps
        if self.settings.wind_correction:
            alpha = self._wind_alpha
            self._wind_north += alpha * (v_north - speed * math.cos(heading) - self._wind_north)
            self._wind_east += alpha * (v_east - speed * math.sin(heading) - self._wind_east)
        d_north, d_east = north - self.center_north_m, east - self.center_east_m
        distance = math.hypot(d_north, d_east)
        self._distance = distance
        side = 1.0 if self.clockwise else -1.0
        radius = self.radius_m
        delta = math.atan(ORBIT_GAIN * (distance - radius) / radius)
        # at the centre the bearing is undefined: take the heading's, so the field points
        # out along the nose (a quarter turn off the tangent less delta)
        gamma = (math.atan2(d_east, d_north) if distance > 1e-6
                 else heading - side * (0.5 * math.pi + delta))
        ground_speed = math.hypot(v_north, v_east)
        rate = side * ground_speed * math.cos(delta) / max(distance, 1e-6)
        rate = max(-self._rate_max, min(self._rate_max, rate))
        course = gamma + side * (0.5 * math.pi + delta)
        wind_n, wind_e = self._wind_north, self._wind_east
        heading_cmd = (heading_for_course(course, wind_n, wind_e, speed) if wind_n or wind_e
                       else course)
        # the error against the reference as the feed-forward alone would advance it this
        # step: the tracker's own law then only corrects what the feed-forward misses
        error = wrap_pi(heading_cmd - smoother.heading_rad - rate * self._dt)
        smoother.step(self.settings.airspeed_mps, self.altitude_m, heading_cmd,
                      self._to_go(error, rate))
        return GuidanceReference(smoother.airspeed_mps, smoother.altitude_m,
                                 smoother.heading_rad, smoother.turn_rate_radps, -1, -1,
                                 distance - radius, Phase.LOITER)
