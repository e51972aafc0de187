"""Wings-level trim of the MH850 and derivative evaluation, done by the project itself.

JSBSim's own trim steps the propeller with a fixed 0.5 s inside ``GetSteadyState`` and
diverges for a propeller this small, and its full trim needs a rudder.  Here the rigid-body
integrators are frozen, the propeller and the elevon servos are run to their steady state
at the given state and commands, and the body accelerations are read back.  Trim solves

.. math::

    \\dot u(\\alpha, \\delta_e, \\delta_T) = 0, \\quad
    \\dot w(\\alpha, \\delta_e, \\delta_T) = 0, \\quad
    \\dot q(\\alpha, \\delta_e, \\delta_T) = 0

for level flight (``theta = alpha``, flight-path angle 0) at a given airspeed and altitude.
The propeller speed is a state of the JSBSim model; in trim and in the derivatives it is at
its equilibrium for the state and throttle (quasi-steady thrust).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import jsbsim
import numpy as np
from scipy.optimize import least_squares

from . import properties as P
from .battery import Battery, BatteryParameters
from .model import NOMINAL_AIRSPEED_MPS, NOMINAL_ALTITUDE_M

__all__ = [
    "RIGID_BODY_STATES",
    "TrimError",
    "TrimResult",
    "evaluate_derivatives",
    "set_rigid_body_state",
    "settle_propeller",
    "trim_wings_level",
]

# Rigid-body state used by trim and linearization, SI: body air velocity [m/s], body rates
# [rad/s], Euler angles [rad], altitude above sea level [m].
RIGID_BODY_STATES = ("u", "v", "w", "p", "q", "r", "phi", "theta", "h")
SETTLE_CHUNK_STEPS = 25
SETTLE_MAX_STEPS = 2000
SPIN_UP_BELOW_RPM = 100.0
SPIN_UP_SCHEDULE = ((1e-4, 200), (1e-3, 300))  # (step [s], steps)


class TrimError(RuntimeError):
    """No wings-level trim with throttle in 0..1 and elevator inside +-0.2."""


@dataclass(frozen=True)
class TrimResult:
    """Wings-level trim, SI units in the names.

    ``motor_power_fraction`` is the shaft power over the motor's maximum shaft power
    (equal to the throttle for JSBSim's electric motor); ``electric_power_w`` is ``V I``
    of the battery model and ``endurance_min`` the time to empty a full battery,
    ``E / (V I / eta_b)``.
    """

    airspeed_mps: float
    altitude_m: float
    alpha_rad: float
    theta_rad: float
    elevator: float
    throttle: float
    propeller_rpm: float
    propeller_torque_nm: float
    thrust_n: float
    shaft_power_w: float
    max_shaft_power_w: float
    motor_power_fraction: float
    electric_power_w: float
    battery_power_w: float
    endurance_min: float
    battery_model: str
    mass_kg: float
    residual_max: float

    @property
    def alpha_deg(self) -> float:
        return math.degrees(self.alpha_rad)

    @property
    def theta_deg(self) -> float:
        return math.degrees(self.theta_rad)

    def as_dict(self) -> dict:
        out = {k: getattr(self, k) for k in self.__dataclass_fields__}
        out["alpha_deg"] = self.alpha_deg
        out["theta_deg"] = self.theta_deg
        return out


def set_rigid_body_state(fdm: jsbsim.FGFDMExec, x: np.ndarray, psi_rad: float = 0.0,
                         lat_deg: float = 45.0, lon_deg: float = 9.0) -> None:
    """Write a rigid-body state (order of :data:`RIGID_BODY_STATES`) as IC and run_ic."""
    u, v, w, p, q, r, phi, theta, h = (float(a) for a in x)
    fdm[P.IC_LAT_GEOD_DEG] = lat_deg
    fdm[P.IC_LON_DEG] = lon_deg
    fdm[P.IC_TERRAIN_FT] = 0.0
    fdm[P.IC_H_SL_FT] = h * P.FT_PER_M
    fdm[P.IC_PHI_RAD] = phi
    fdm[P.IC_THETA_RAD] = theta
    fdm[P.IC_PSI_RAD] = psi_rad
    fdm[P.IC_U_FPS] = u * P.FT_PER_M
    fdm[P.IC_V_FPS] = v * P.FT_PER_M
    fdm[P.IC_W_FPS] = w * P.FT_PER_M
    fdm[P.IC_P_RADPS] = p
    fdm[P.IC_Q_RADPS] = q
    fdm[P.IC_R_RADPS] = r
    fdm.run_ic()


def _freeze(fdm: jsbsim.FGFDMExec, frozen: bool) -> None:
    # 0 = no integration; 1 = rectangular Euler... JSBSim defaults: rates Adams-Bashforth 2,
    # positions Adams-Bashforth 3 (values 2 and 3) which we restore.
    values = (0, 0, 0, 0) if frozen else (2, 2, 3, 3)
    for name, value in zip(P.INTEGRATORS, values):
        fdm[name] = value


def settle_propeller(fdm: jsbsim.FGFDMExec, throttle: float, elevator: float,
                     aileron: float, rtol: float = 1e-9) -> int:
    """Hold the airframe, run the motor, propeller and servos to steady state.

    ``run_ic`` leaves the propeller at 0 rpm, where JSBSim's motor torque ``P / omega``
    is singular: one 0.01 s step of a 1.5e-5 kg m^2 propeller would overshoot to
    200,000 rpm and oscillate.  From a standstill the propeller is therefore spun up with
    0.1 ms steps first, then settled at the plant step.  Rigid-body integrators are frozen
    while this runs and restored afterwards.  Returns the number of plant steps it took.
    """
    fdm[P.THROTTLE_CMD] = throttle
    fdm[P.ELEVATOR_CMD] = elevator
    fdm[P.AILERON_CMD] = aileron
    fdm[P.SET_RUNNING] = -1
    _freeze(fdm, True)
    plant_dt_s = fdm.get_delta_t()
    steps = 0
    previous = -1.0
    try:
        if fdm[P.PROP_RPM] < SPIN_UP_BELOW_RPM:
            # 0.1 ms steps until the propeller turns, then 1 ms steps to near equilibrium
            for dt_s, count in SPIN_UP_SCHEDULE:
                fdm.set_dt(dt_s)
                for _ in range(count):
                    fdm.run()
            fdm.set_dt(plant_dt_s)
        while steps < SETTLE_MAX_STEPS:
            for _ in range(SETTLE_CHUNK_STEPS):
                fdm.run()
            steps += SETTLE_CHUNK_STEPS
            rpm = fdm[P.PROP_RPM]
            if abs(rpm - previous) <= rtol * max(abs(rpm), 1.0) and steps >= 100:
                break
            previous = rpm
    finally:
        fdm.set_dt(plant_dt_s)
        _freeze(fdm, False)
    return steps


def evaluate_derivatives(fdm: jsbsim.FGFDMExec, x: np.ndarray, command: np.ndarray,
                         psi_rad: float = 0.0) -> np.ndarray:
    """Time derivative of the rigid-body state at ``x`` and ``command``.

    ``command`` is ``[throttle, elevator, aileron]``.  Body accelerations come from JSBSim
    with the propeller at equilibrium; the Euler-angle and altitude rates are

    .. math::

        \\dot\\phi = p + (q \\sin\\phi + r \\cos\\phi)\\tan\\theta, \\quad
        \\dot\\theta = q\\cos\\phi - r\\sin\\phi, \\quad
        \\dot h = u\\sin\\theta - v\\sin\\phi\\cos\\theta - w\\cos\\phi\\cos\\theta .
    """
    set_rigid_body_state(fdm, x, psi_rad)
    settle_propeller(fdm, float(command[0]), float(command[1]), float(command[2]))
    u, v, w, p, q, r, phi, theta, h = x
    return np.array([
        fdm[P.UDOT_FPS2] * P.M_PER_FT,
        fdm[P.VDOT_FPS2] * P.M_PER_FT,
        fdm[P.WDOT_FPS2] * P.M_PER_FT,
        fdm[P.PDOT_RADPS2],
        fdm[P.QDOT_RADPS2],
        fdm[P.RDOT_RADPS2],
        p + (q * math.sin(phi) + r * math.cos(phi)) * math.tan(theta),
        q * math.cos(phi) - r * math.sin(phi),
        u * math.sin(theta) - v * math.sin(phi) * math.cos(theta)
        - w * math.cos(phi) * math.cos(theta),
    ])


def level_state(airspeed_mps: float, altitude_m: float, alpha_rad: float) -> np.ndarray:
    """Wings-level, zero flight-path-angle state at ``alpha`` (``theta = alpha``)."""
    return np.array([airspeed_mps * math.cos(alpha_rad), 0.0, airspeed_mps * math.sin(alpha_rad),
                     0.0, 0.0, 0.0, 0.0, alpha_rad, altitude_m])


def trim_wings_level(fdm: jsbsim.FGFDMExec, airspeed_mps: float = NOMINAL_AIRSPEED_MPS,
                     altitude_m: float = NOMINAL_ALTITUDE_M,
                     battery: BatteryParameters = BatteryParameters(),
                     tolerance: float = 1e-7) -> TrimResult:
    """Solve ``udot = wdot = qdot = 0`` for (alpha, elevator, throttle) in level flight.

    Raises
    ------
    TrimError
        If no solution with throttle in [0, 1] and elevator in [-0.2, 0.2] exists.
    """
    if not (airspeed_mps > 0.0 and math.isfinite(airspeed_mps)):
        raise ValueError(f"airspeed must be positive, got {airspeed_mps!r}")
    if not (altitude_m >= 0.0 and math.isfinite(altitude_m)):
        raise ValueError(f"altitude must be >= 0 m, got {altitude_m!r}")

    def residual(z: np.ndarray) -> np.ndarray:
        alpha, elevator, throttle = z
        d = evaluate_derivatives(fdm, level_state(airspeed_mps, altitude_m, alpha),
                                 np.array([throttle, elevator, 0.0]))
        # accelerations in m/s^2 and rad/s^2; q-dot scaled so all three weigh alike
        return np.array([d[0], d[2], d[4] * 0.1])

    solution = least_squares(
        residual, x0=np.array([0.09, 0.05, 0.45]),
        bounds=([-0.2, -0.2, 0.0], [0.45, 0.2, 1.0]),
        xtol=1e-12, ftol=1e-14, gtol=1e-14, diff_step=1e-6, max_nfev=200,
    )
    alpha, elevator, throttle = (float(a) for a in solution.x)
    final = residual(solution.x)
    residual_max = float(np.max(np.abs(final)))
    if residual_max > tolerance:
        raise TrimError(
            f"no wings-level trim at {airspeed_mps:.2f} m/s, {altitude_m:.0f} m: residual "
            f"{residual_max:.2e} with alpha {math.degrees(alpha):.2f} deg, elevator "
            f"{elevator:+.3f}, throttle {throttle:.3f} (limits: throttle 0..1, elevator +-0.2)")
    # the last residual call left the model settled at the solution
    rpm = fdm[P.PROP_RPM]
    torque_nm = -fdm[P.PROP_TORQUE_FTLB] * P.NM_PER_FTLB  # sense +1: JSBSim reports it negative
    speed_radps = rpm * P.RPM_TO_RADPS
    shaft_power_w = fdm[P.ENGINE_POWER_HP] * P.W_PER_HP
    max_shaft_power_w = shaft_power_w / throttle if throttle > 0 else float("nan")
    cells = Battery(battery)
    current_a, voltage_v = map(float, cells.electric(torque_nm, speed_radps))
    return TrimResult(
        airspeed_mps=airspeed_mps,
        altitude_m=altitude_m,
        alpha_rad=alpha,
        theta_rad=alpha,
        elevator=elevator,
        throttle=throttle,
        propeller_rpm=rpm,
        propeller_torque_nm=torque_nm,
        thrust_n=fdm[P.THRUST_LBS] * 4.4482216152605,
        shaft_power_w=shaft_power_w,
        max_shaft_power_w=max_shaft_power_w,
        motor_power_fraction=shaft_power_w / max_shaft_power_w,
        electric_power_w=current_a * voltage_v,
        battery_power_w=cells.power_w(torque_nm, speed_radps),
        endurance_min=cells.endurance_s(torque_nm, speed_radps) / 60.0,
        battery_model=battery.model,
        mass_kg=fdm["inertia/mass-slugs"] * 14.593902937,
        residual_max=residual_max,
    )
