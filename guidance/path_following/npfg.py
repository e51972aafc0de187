"""NPFG: nonlinear path-following guidance for small, slow fixed wings in strong wind.

Stastny & Siegwart (IROS 2019, "On flying backwards: preventing run-away of small,
low-speed, fixed-wing UAVs in strong winds"), the guidance PX4 flies since v1.14, with
PX4's defaults (``NPFG_PERIOD`` 10 s, ``NPFG_DAMPING`` 0.7). Every period:

1. **Track-error boundary and bearing.** ``e`` the signed track error (positive right of
   the path), ``t`` the path's unit tangent, ``e_b = V_G T_b`` the track-error boundary
   (``V_G`` the ground speed, ``T_b = zeta T`` the look-ahead time; below 1 m/s
   ``e_b = T_b (V_G**2 + 1) / 2``, continuous and positive). With ``e_n = min(|e| / e_b, 1)``
   the look-ahead angle ``theta_l = pi / 2 (1 - e_n)**2`` turns the bearing from the path's
   normal (far off track) to its tangent (on track):

       b = cos(theta_l) n_e + sin(theta_l) t,    n_e the unit normal toward the path.

2. **Bearing feasibility.** With the wind ``w``, its component across the bearing
   ``w_x = b x w`` and along it ``w_b = w . b``, the bearing can be made good at the
   airspeed ``v_A`` when ``|w_x| < v_A`` and, in a wind stronger than ``v_A``, only
   downwind (``w_b > 0``). The continuous feasibility, over a buffer ``dv`` (1.5 m/s),

       lambda = sin(pi / 2 sat((v_A - w') / dv))**2,   w' = |w_x| if w_b >= 0, else |w|,

   is 1 where the bearing is feasible with margin and 0 where it is not.

3. **Air-velocity reference.** The wind triangle gives the feasible one,
   ``a_f = sqrt(v_A**2 - w_x**2) b - w_x n_b`` (``n_b`` the right normal of ``b``), which
   cancels the crosswind; where no heading makes the bearing good, the infeasible one,
   ``a_i = v_A unit(sqrt(max(|w|**2 - v_A**2, 0)) b - w)``, points the nose into the wind
   so the aircraft drifts back at the least ground speed instead of turning downwind and
   running away. The reference is ``a_ref = lambda a_f + (1 - lambda) a_i``.

4. **Lateral acceleration.** ``eta`` the angle from the air velocity ``v_A (cos psi,
   sin psi)`` to ``a_ref``:

       a = k_p v_A sin(eta) + lambda sin(theta_l)**2 a_ff,    k_p = 4 pi zeta / T,

   ``sin(eta)`` held at +-1 beyond 90 deg. The feedforward keeps a curved path: in steady
   wind, for the ground velocity to turn with the path at ``omega = kappa_p V_Gt``
   (``kappa_p = kappa / (1 - kappa e)`` the curvature of the parallel path through the
   aircraft, ``V_Gt`` the ground speed along ``t``), the crab angle
   ``-asin(w_n / v_A)`` (``w_n = t x w``) changes at ``omega w_t / V_At``
   (``w_t = w . t``, ``V_At = sqrt(v_A**2 - w_n**2)``), so the heading turns at
   ``omega (1 + w_t / V_At)`` and

       a_ff = v_A kappa_p V_Gt (1 + w_t / V_At),

   which is ``V**2 / R`` on a circle in still air. It is faded in near the track
   (``sin(theta_l)**2``) and out where the bearing is infeasible (``lambda``).

Linearized about a straight line in still air (``e_n`` small, ``theta_l ~ pi / 2 - pi e /
e_b``, ``eta ~ -pi e / e_b - e' / V``): ``e'' + k_p e' + k_p pi / T_b e = 0``, natural
frequency ``2 pi / T`` and damping ``zeta``, as designed.

Waypoint acceptance as PX4's for a fixed wing: inside the NPFG switch distance,
``NPFG_SW_DST_MLT`` (0.32) times ``e_b`` (30 m at 13.5 m/s; PX4's ``NAV_ACC_RAD`` is not used
for fixed wings). There is no finish line; a waypoint passed outside that distance is flown
to directly (:class:`guidance.path_following.PathFollowingGuidance`).

Not modelled: PX4's automatic period bounds (from the roll time constant; inactive at
``T = 10 s``) and the airspeed increase for a minimum ground speed or track keeping in
excess wind (``NPFG_EN_MIN_GSP``, ``NPFG_EN_TK_EX``): the airspeed reference stays the
cruise airspeed for every law, so the autopilot is given the same ``u_ref``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from guidance.path_following.state import (LateralCommand, VehicleState,
                                           check_period_and_damping)
from guidance.settings import SettingsError

__all__ = ["NPFGLaw", "NPFGSettings", "bearing_feasibility", "look_ahead_angle_rad",
           "npfg_lateral_acceleration", "track_error_bound_m"]

#: Radius below which the parallel path's curvature is not followed, m.
MIN_FRAME_RADIUS_M = 1.0


@dataclass(frozen=True)
class NPFGSettings:
    """Parameters of NPFG (PX4's defaults).

    Attributes
    ----------
    period_s : float
        ``T``, s (``NPFG_PERIOD``).
    damping : float
        ``zeta`` (``NPFG_DAMPING``), in (0, 1.5].
    switch_distance_multiplier : float
        ``NPFG_SW_DST_MLT``: the waypoint switch distance over the track-error boundary,
        in (0, 1].
    airspeed_buffer_mps : float
        ``dv``: the margin over which the bearing feasibility falls from 1 to 0, m/s.
    """

    period_s: float = 10.0
    damping: float = 0.7
    switch_distance_multiplier: float = 0.32
    airspeed_buffer_mps: float = 1.5

    def __post_init__(self) -> None:
        check_period_and_damping(self)
        if not 0 < self.switch_distance_multiplier <= 1:
            raise SettingsError("switch_distance_multiplier: expected 0 < value <= 1, got "
                                f"{self.switch_distance_multiplier!r}")
        if not self.airspeed_buffer_mps > 0:
            raise SettingsError("airspeed_buffer_mps: expected a value > 0, got "
                                f"{self.airspeed_buffer_mps!r}")

    @property
    def p_gain_per_s(self) -> float:
        """``k_p = 4 pi zeta / T``, 1/s."""
        return 4.0 * math.pi * self.damping / self.period_s

    @property
    def time_constant_s(self) -> float:
        """``T_b = zeta T``, s."""
        return self.damping * self.period_s


def track_error_bound_m(ground_speed_mps: float, time_constant_s: float) -> float:
    """``e_b = V_G T_b`` above 1 m/s, ``T_b (V_G**2 + 1) / 2`` below, m."""
    if ground_speed_mps >= 1.0:
        return ground_speed_mps * time_constant_s
    return 0.5 * time_constant_s * (ground_speed_mps * ground_speed_mps + 1.0)


def look_ahead_angle_rad(normalized_track_error: float) -> float:
    """``theta_l = pi / 2 (1 - e_n)**2`` for ``e_n`` in [0, 1]: pi/2 on track, 0 at the
    boundary."""
    e_n = min(max(normalized_track_error, 0.0), 1.0)
    return 0.5 * math.pi * (1.0 - e_n) ** 2


def bearing_feasibility(wind_cross_mps: float, wind_along_mps: float, airspeed_mps: float,
                        wind_speed_mps: float, buffer_mps: float) -> float:
    """``lambda = sin(pi / 2 sat((v_A - w') / dv))**2`` (module docstring, step 2)."""
    effective = abs(wind_cross_mps) if wind_along_mps >= 0.0 else wind_speed_mps
    ratio = min(max((airspeed_mps - effective) / buffer_mps, 0.0), 1.0)
    return math.sin(0.5 * math.pi * ratio) ** 2


def npfg_lateral_acceleration(path, state: VehicleState, settings: NPFGSettings
                              ) -> LateralCommand:
    """The NPFG command on ``path`` (module docstring, steps 1 to 4).

    Returns
    -------
    LateralCommand
        Acceleration (m/s^2, positive right), the heading of ``a_ref`` as the course
        reference, and the bearing feasibility ``lambda``.
    """
    point = path.point(state.north_m, state.east_m)
    t_n, t_e = point.tangent_north, point.tangent_east
    e = point.track_error_m
    g_n, g_e = state.v_north_mps, state.v_east_mps
    w_n, w_e = state.wind_north_mps, state.wind_east_mps
    v_a = state.airspeed_mps
    wind = math.hypot(w_n, w_e)
    # 1. bearing
    bound = track_error_bound_m(math.hypot(g_n, g_e), settings.time_constant_s)
    theta = look_ahead_angle_rad(abs(e) / bound)
    toward = -1.0 if e > 0.0 else 1.0  # the right normal (-t_e, t_n) points away if e > 0
    c, s = math.cos(theta), math.sin(theta)
    b_n = c * toward * (-t_e) + s * t_n
    b_e = c * toward * t_n + s * t_e
    # 2. feasibility; wind across (b x w, positive toward the right of b) and along b
    w_x = b_n * w_e - b_e * w_n
    w_b = b_n * w_n + b_e * w_e
    feasibility = bearing_feasibility(w_x, w_b, v_a, wind, settings.airspeed_buffer_mps)
    # 3. air-velocity reference
    along = math.sqrt(max(v_a * v_a - w_x * w_x, 0.0))
    ref_n = along * b_n + w_x * b_e  # - w_x times the right normal (-b_e, b_n)
    ref_e = along * b_e - w_x * b_n
    if feasibility < 1.0:
        excess = math.sqrt(max(wind * wind - v_a * v_a, 0.0))
        inf_n, inf_e = excess * b_n - w_n, excess * b_e - w_e
        norm = math.hypot(inf_n, inf_e)
        inf_n, inf_e = (v_a * inf_n / norm, v_a * inf_e / norm) if norm > 0 else (
            v_a * b_n, v_a * b_e)
        ref_n = feasibility * ref_n + (1.0 - feasibility) * inf_n
        ref_e = feasibility * ref_e + (1.0 - feasibility) * inf_e
    # 4. lateral acceleration from the air-velocity error, then the curvature feedforward
    h_n, h_e = math.cos(state.heading_rad), math.sin(state.heading_rad)
    ref_norm = math.hypot(ref_n, ref_e)
    if ref_norm > 0.0:
        cross = (h_n * ref_e - h_e * ref_n) / ref_norm
        dot = (h_n * ref_n + h_e * ref_e) / ref_norm
        sine = cross if dot >= 0.0 else math.copysign(1.0, cross)
        course = math.atan2(ref_e, ref_n)
    else:
        sine, course = 0.0, state.heading_rad
    accel = settings.p_gain_per_s * v_a * sine
    kappa = point.curvature_1pm
    if kappa != 0.0:
        kappa_p = kappa / max(1.0 - kappa * e, abs(kappa) * MIN_FRAME_RADIUS_M)
        ground_along = max(g_n * t_n + g_e * t_e, 0.0)
        wind_along = w_n * t_n + w_e * t_e
        wind_normal = t_n * w_e - t_e * w_n
        air_along = max(math.sqrt(max(v_a * v_a - wind_normal * wind_normal, 0.0)),
                        settings.airspeed_buffer_mps)
        feedforward = v_a * kappa_p * ground_along * (1.0 + wind_along / air_along)
        accel += feasibility * s * s * feedforward
    return LateralCommand(accel, course, feasibility)


class NPFGLaw:
    """PX4's NPFG as a law of :class:`guidance.path_following.PathFollowingGuidance`.

    Waypoint acceptance: inside the switch distance
    ``switch_distance_multiplier * e_b(V_G)``; no finish line.

    Parameters
    ----------
    settings : NPFGSettings, optional
        The law's parameters; PX4's defaults when omitted.
    """

    name = "npfg"
    finish_line = False

    def __init__(self, settings: NPFGSettings | None = None) -> None:
        self.settings = settings if settings is not None else NPFGSettings()

    def acceptance_radius_m(self, ground_speed_mps: float) -> float:
        """The NPFG switch distance at this ground speed, m."""
        s = self.settings
        return s.switch_distance_multiplier * track_error_bound_m(ground_speed_mps,
                                                                  s.time_constant_s)

    def command(self, path, state: VehicleState) -> LateralCommand:
        """:func:`npfg_lateral_acceleration` with this law's settings."""
        return npfg_lateral_acceleration(path, state, self.settings)
