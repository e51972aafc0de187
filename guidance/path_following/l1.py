"""L1 guidance (Park, Deyst & How, AIAA GNC 2004) with ArduPlane's period and damping.

Park, Deyst and How steer toward a reference point on the path at the distance ``L1``
ahead of the aircraft (:meth:`LinePath.l1_point`): with ``eta`` the angle from the ground
velocity to the line of sight to that point, the lateral acceleration command is

    a = K V**2 / L1 sin(eta),     V the ground speed,

with ``K = 2`` in the paper. Linearized about a straight line (track error ``e``, positive
right, ``eta ~ -(e / L1 + e' / V)``) it gives

    e'' + K (V / L1) e' + K (V / L1)**2 e = 0,

a second-order system of natural frequency ``sqrt(K) V / L1`` and damping ``sqrt(K) / 2``.
ArduPlane states the law by a period ``T`` and a damping ``zeta`` instead: choosing

    L1 = zeta T V / pi,     K = 4 zeta**2

makes the natural frequency ``2 zeta V / L1 = 2 pi / T`` and the damping ``zeta`` whatever
the ground speed (defaults ``T = 20 s``, ``zeta = 0.75``: ``L1 = 64.5 m`` at 13.5 m/s).
Since ``V`` is the ground speed and ``eta`` is measured from the ground velocity, the law
needs no wind estimate: a crosswind only changes the heading at which ``eta = 0``.

On a circle of radius ``R`` with the aircraft on it, the reference point is a chord ``L1``
ahead and ``sin(eta) = L1 / (2 R)``, so Park's ``K = 2`` demands exactly the centripetal
``V**2 / R``; ArduPlane's ``K = 4 zeta**2`` demands ``2 zeta**2 V**2 / R`` (1.125 times it at
``zeta = 0.75``) and would settle inside the circle. So on a curved path the command adds
``(1 - K / 2) kappa V**2`` (``kappa`` the signed curvature): the exact centripetal demand on
the path, the designed period and damping about it. On the missions' straight legs
``kappa = 0`` and the law is ArduPlane's.

Beyond 90 deg (reference point behind the aircraft) ``sin(eta)`` is held at +-1, the
largest demand in the direction of the point. Far from a line the intercept angle is capped
at ``max_intercept_deg`` (45 deg; :meth:`LinePath.l1_point`). The bank reference is
``phi = atan(a / g)`` (:mod:`guidance.path_following.follower`, which also applies the
bank and bank-rate limits of the paper's heading loop).

Not modelled: ArduPlane's cross-track integrator (``NAVL1_XTRACK_I``, not in the paper),
its loiter controller and its turn-angle-dependent waypoint radius.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from guidance.path_following.state import (LateralCommand, VehicleState,
                                           check_period_and_damping)
from guidance.settings import SettingsError

__all__ = ["L1Law", "L1Settings", "l1_distance_m", "l1_lateral_acceleration"]

#: Ground speed below which ``L1`` and the gain are computed at this floor, m/s (a
#: stationary aircraft has no ground course to steer).
MIN_GROUND_SPEED_MPS = 1.0


@dataclass(frozen=True)
class L1Settings:
    """Parameters of the L1 law (ArduPlane's defaults).

    Attributes
    ----------
    period_s : float
        ``T``: period of the undamped linear response about a line, s (``NAVL1_PERIOD``).
    damping : float
        ``zeta``: damping of that response (``NAVL1_DAMPING``), in (0, 1.5].
    max_intercept_deg : float
        Largest angle between the line of sight and a line far from it, deg, in (0, 90).
    """

    period_s: float = 20.0
    damping: float = 0.75
    max_intercept_deg: float = 45.0

    def __post_init__(self) -> None:
        check_period_and_damping(self)
        if not 0 < self.max_intercept_deg < 90:
            raise SettingsError(
                f"max_intercept_deg: expected 0 < value < 90, got {self.max_intercept_deg!r}")

    @property
    def gain(self) -> float:
        """``K = 4 zeta**2``."""
        return 4.0 * self.damping * self.damping


def l1_distance_m(settings: L1Settings, ground_speed_mps: float) -> float:
    """``L1 = zeta T V / pi``, m, with ``V`` floored at ``MIN_GROUND_SPEED_MPS``."""
    speed = max(ground_speed_mps, MIN_GROUND_SPEED_MPS)
    return settings.damping * settings.period_s * speed / math.pi


def l1_lateral_acceleration(path, state: VehicleState, settings: L1Settings) -> LateralCommand:
    """The L1 command on ``path`` (a :class:`LinePath` or :class:`CirclePath`).

    ``a = K V**2 / L1 sin(eta) + (1 - K / 2) kappa V**2`` (module docstring); ``eta`` the
    signed angle from the ground velocity to the line of sight (positive to the right),
    ``sin(eta)`` held at +-1 beyond 90 deg.

    Returns
    -------
    LateralCommand
        The acceleration (m/s^2, positive right) and the bearing of the line of sight as the
        course reference.
    """
    v_north, v_east = state.v_north_mps, state.v_east_mps
    speed = math.hypot(v_north, v_east)
    if speed < MIN_GROUND_SPEED_MPS:  # no ground course: steer from the heading
        v_north = MIN_GROUND_SPEED_MPS * math.cos(state.heading_rad)
        v_east = MIN_GROUND_SPEED_MPS * math.sin(state.heading_rad)
        speed = MIN_GROUND_SPEED_MPS
    l1 = l1_distance_m(settings, speed)
    n_ref, e_ref = path.l1_point(state.north_m, state.east_m, l1,
                                 math.radians(settings.max_intercept_deg))
    los_north, los_east = n_ref - state.north_m, e_ref - state.east_m
    los = math.hypot(los_north, los_east)
    k = settings.gain
    if los > 0.0:
        cross = (v_north * los_east - v_east * los_north) / (speed * los)  # sin(eta)
        dot = (v_north * los_north + v_east * los_east) / (speed * los)
        sine = cross if dot >= 0.0 else math.copysign(1.0, cross)
        course = math.atan2(los_east, los_north)
    else:  # on the reference point itself
        sine, course = 0.0, math.atan2(v_east, v_north)
    kappa = path.point(state.north_m, state.east_m).curvature_1pm
    accel = k * speed * speed / l1 * sine + (1.0 - 0.5 * k) * kappa * speed * speed
    return LateralCommand(accel, course)


class L1Law:
    """ArduPlane's L1 as a law of :class:`guidance.path_following.PathFollowingGuidance`.

    Waypoint acceptance as ArduPlane's: inside the waypoint radius (``WP_RADIUS``, here the
    mission's proximity radius) or past the waypoint's finish line (the perpendicular to
    the leg through it).

    Parameters
    ----------
    settings : L1Settings, optional
        The law's parameters; ArduPlane's defaults when omitted.
    waypoint_radius_m : float
        ``WP_RADIUS``, m.
    """

    name = "l1"
    finish_line = True

    def __init__(self, settings: L1Settings | None = None, *,
                 waypoint_radius_m: float = 20.0) -> None:
        self.settings = settings if settings is not None else L1Settings()
        self.waypoint_radius_m = float(waypoint_radius_m)

    def acceptance_radius_m(self, ground_speed_mps: float) -> float:
        """``WP_RADIUS``, m, whatever the ground speed."""
        return self.waypoint_radius_m

    def command(self, path, state: VehicleState) -> LateralCommand:
        """:func:`l1_lateral_acceleration` with this law's settings."""
        return l1_lateral_acceleration(path, state, self.settings)
