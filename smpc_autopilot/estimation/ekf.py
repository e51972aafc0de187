"""An error-state extended Kalman filter for the MH850's autopilot: IMU prediction, GPS,
barometer, pitot airspeed and magnetic heading updates (:class:`NavigationEKF`).

The nominal state is the attitude quaternion ``q`` (body to NED), the NED velocity ``v``
and position ``p`` (about home), the gyro and accelerometer biases ``b_g``, ``b_a`` and the
horizontal wind ``w`` (NE). The filter's covariance is that of the 17 error states

.. math::

    \\delta x = [\\delta\\theta, \\delta v, \\delta p, \\delta b_g, \\delta b_a, \\delta w],
    \\qquad R_{true} = (I + [\\delta\\theta]_\\times) R,

with the attitude error in the navigation frame, as in a multiplicative EKF (Markley,
J. Guid. Control Dyn. 2003; the error-state form of Sola, "Quaternion kinematics for the
error-state Kalman filter", 2017). Over an IMU interval ``dt`` with delta angle
``d_theta`` and delta velocity ``d_v`` (PX4's EKF2 predicts on these; ``d_v`` in the body
frame at the interval's start, :meth:`aircraft.sensors.Imu.increments`),
``omega = d_theta / dt - b_g``, ``f = d_v / dt - b_a``:

.. math::

    q \\leftarrow q \\otimes \\mathrm{Exp}(\\omega\\,dt), \\quad
    v \\leftarrow v + (R f + g)\\,dt, \\quad p \\leftarrow p + v\\,dt + (R f + g)\\,dt^2/2,

and the error dynamics (:func:`error_jacobian`, checked against finite differences of the
nominal prediction in ``tests/smpc_autopilot/test_ekf.py``)

.. math::

    \\dot{\\delta\\theta} = -R\\,\\delta b_g, \\quad
    \\dot{\\delta v} = -[R f]_\\times \\delta\\theta - R\\,\\delta b_a, \\quad
    \\dot{\\delta p} = \\delta v,

discretized as ``F = I + A dt``. The measurements and their Jacobians in the error state:

* GPS position and velocity (``H`` selects ``delta p``, ``delta v``); the fix, ``latency_s``
  old, is carried forward by its velocity and the estimated acceleration before it is
  fused (a first-order stand-in for EKF2's delayed fusion horizon);
* barometric altitude ``h = -p_d + b_h``;
* true airspeed ``|v - [w; 0]|``;
* magnetic heading ``psi = atan2(R_10, R_00) + b_psi``, whose derivative in ``delta theta`` follows
  from ``dR / d delta theta_i = [e_i]x R``;
* a synthetic sideslip of zero, ``beta = b_y / |a| = 0`` with ``a = v - [w; 0]`` and
  ``b = R' a`` (PX4's EKF2 fuses it on fixed wings, ``EKF2_FUSE_BETA``): it makes the wind
  observable across the track, where the side airspeed the lateral loop reads comes from;
  ``db / d delta theta = R' [a]x``, ``db / d delta v = R'``, ``db / d delta w = -R'[:, :2]``.

After each update the error is injected into the nominal state and reset to zero. The
estimate is turned into what the autopilot reads (:meth:`NavigationEKF.air_state`): body
airspeed components ``R' (v - w)``, ``alpha = atan2(w_b, u)``, the Euler angles, the
bias-corrected body rates (of the latest gyro sample), the altitude.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["EKFSettings", "NavigationEKF", "error_jacobian", "quaternion_to_rotation",
           "euler_from_rotation", "rotation_exp", "attitude_error", "N_ERROR_STATES"]

GRAVITY_MPS2 = 9.80665
N_ERROR_STATES = 19
TH, VEL, POS, BG, BA, WIND = (slice(0, 3), slice(3, 6), slice(6, 9), slice(9, 12),
                              slice(12, 15), slice(15, 17))
BARO = 17   # the barometer's offset, m
MAG = 18    # the magnetometer's heading offset, rad


@dataclass(frozen=True)
class EKFSettings:
    """Noise of the filter's models (1-sigma) and the GPS latency its fixes are carried
    forward by. PX4 EKF2's defaults are the starting point (``EKF2_GYR_B_NOISE`` 0.001
    rad/s^2, ``EKF2_ACC_B_NOISE`` 0.003 m/s^3, ``EKF2_GPS_V_NOISE`` 0.3 m/s,
    ``EKF2_BARO_NOISE`` 3.5 m). The increments' noise (EKF2: 0.015 rad/s, 0.35 m/s^2)
    covers what the filter does not estimate, the IMU's scale errors (uniform in +-3 %,
    1.7 % RMS): 1.7 % of 1 g is 0.17 m/s^2, 1.7 % of a 0.2 rad/s turn 0.0035 rad/s; so
    0.2 m/s^2 and 0.004 rad/s, which put the NEES of eight paddy flights inside its
    chi-square band (``tests/campaigns/test_sensing.py``). The GPS (EKF2: 0.5 m, 0.3 m/s),
    the airspeed (EKF2: 1.4 m/s) and the heading (EKF2: 0.3 rad) are set near this
    aircraft's sensors (:mod:`aircraft.sensors`: 2.5 m CEP, vertical 1.5 x, 0.05 m/s,
    0.13 m/s, 1 deg) with margin for the GPS latency's carry-forward; the barometer's
    drift is a state of its own. The wind's random walk, 0.02 m/s^2, was chosen on the
    slowest paddy runs of seed 4242 (CTE on straights 1.31 m against 2.09 m at 0.1
    m/s^2). The synthetic sideslip's 0.3 rad is EKF2's ``EKF2_BETA_NOISE`` default."""

    gyro_noise_radps: float = 0.004
    accel_noise_mps2: float = 0.2
    gyro_bias_noise_radps2: float = 0.001
    accel_bias_noise_mps3: float = 0.003
    wind_noise_mps2: float = 0.02
    baro_offset_noise_mps: float = 0.05
    mag_offset_noise_radps: float = 1e-4
    gps_position_noise_m: float = 2.0
    gps_vertical_noise_m: float = 3.2
    gps_velocity_noise_mps: float = 0.07
    baro_noise_m: float = 1.0
    airspeed_noise_mps: float = 0.3
    heading_noise_rad: float = 0.02
    sideslip_noise_rad: float = 0.3
    gps_latency_s: float = 0.12


def skew(a: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


def quaternion_to_rotation(q: np.ndarray) -> np.ndarray:
    """Body-to-NED rotation of the unit quaternion ``q = [w, x, y, z]``."""
    w, x, y, z = q
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def rotation_exp(phi: np.ndarray) -> np.ndarray:
    """The unit quaternion of the rotation vector ``phi``."""
    angle = float(np.linalg.norm(phi))
    if angle < 1e-12:
        return np.array([1.0, *(0.5 * phi)]) / math.sqrt(1.0 + 0.25 * angle * angle)
    axis = phi / angle
    return np.array([math.cos(0.5 * angle), *(math.sin(0.5 * angle) * axis)])


def quaternion_multiply(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return np.array([w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
                     w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                     w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
                     w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2])


def quaternion_from_euler(phi: float, theta: float, psi: float) -> np.ndarray:
    cr, sr = math.cos(phi / 2), math.sin(phi / 2)
    cp, sp = math.cos(theta / 2), math.sin(theta / 2)
    cy, sy = math.cos(psi / 2), math.sin(psi / 2)
    return np.array([cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy,
                     cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy])


def attitude_error(R_est: np.ndarray, R_true: np.ndarray) -> np.ndarray:
    """The small rotation ``delta theta`` with ``R_est = (I + [delta theta]x) R_true``, in
    the navigation frame (the filter's error convention): the skew part of ``R_est
    R_true'``."""
    E = R_est @ R_true.T
    return 0.5 * np.array([E[2, 1] - E[1, 2], E[0, 2] - E[2, 0], E[1, 0] - E[0, 1]])


def euler_from_rotation(R: np.ndarray) -> tuple[float, float, float]:
    """(phi, theta, psi) of the body-to-NED rotation (ZYX)."""
    theta = -math.asin(max(-1.0, min(1.0, R[2, 0])))
    return math.atan2(R[2, 1], R[2, 2]), theta, math.atan2(R[1, 0], R[0, 0])


def error_jacobian(R: np.ndarray, specific_force_body: np.ndarray, dt: float) -> np.ndarray:
    """``F = I + A dt`` of the error dynamics (module docstring) over ``dt``, with the
    position's ``dt^2 / 2`` terms of the nominal prediction (``p`` moves by ``v dt + (R f +
    g) dt^2 / 2``)."""
    A = np.zeros((N_ERROR_STATES, N_ERROR_STATES))
    A[TH, BG] = -R
    A[VEL, TH] = -skew(R @ specific_force_body)
    A[VEL, BA] = -R
    A[POS, VEL] = np.eye(3)
    F = np.eye(N_ERROR_STATES) + A * dt
    F[POS, TH] = 0.5 * dt * dt * A[VEL, TH]
    F[POS, BA] = 0.5 * dt * dt * A[VEL, BA]
    return F


class NavigationEKF:
    """The filter (module docstring), started from an initial estimate.

    Parameters
    ----------
    settings : EKFSettings
    attitude_rad : (phi, theta, psi)
    velocity_ned_mps, position_ned_m : array (3,)
    initial_sigma : dict, optional
        1-sigma of the initial errors: ``attitude_rad``, ``velocity_mps``, ``position_m``,
        ``gyro_bias_radps``, ``accel_bias_mps2``, ``wind_mps``.
    """

    def __init__(self, settings: EKFSettings, attitude_rad, velocity_ned_mps, position_ned_m,
                 initial_sigma: dict | None = None):
        self.settings = settings
        self.q = quaternion_from_euler(*attitude_rad)
        self.v = np.array(velocity_ned_mps, float)
        self.p = np.array(position_ned_m, float)
        self.b_g = np.zeros(3)
        self.b_a = np.zeros(3)
        self.wind = np.zeros(2)
        self.baro_offset = 0.0
        self.mag_offset = 0.0
        s = {"attitude_rad": 0.05, "velocity_mps": 0.5, "position_m": 3.0,
             "gyro_bias_radps": 0.005, "accel_bias_mps2": 0.05, "wind_mps": 2.0,
             "baro_offset_m": 1.0, "mag_offset_rad": 0.05, **(initial_sigma or {})}
        sigma = np.concatenate([np.full(3, s["attitude_rad"]), np.full(3, s["velocity_mps"]),
                                np.full(3, s["position_m"]), np.full(3, s["gyro_bias_radps"]),
                                np.full(3, s["accel_bias_mps2"]), np.full(2, s["wind_mps"]),
                                [s["baro_offset_m"], s["mag_offset_rad"]]])
        self.P = np.diag(sigma ** 2)
        self.rate_radps = np.zeros(3)
        self.force_mps2 = np.array([0.0, 0.0, -GRAVITY_MPS2])

    @property
    def R(self) -> np.ndarray:
        return quaternion_to_rotation(self.q)

    # ------------------------------------------------------------------ prediction
    def predict(self, delta_angle_rad: np.ndarray, delta_velocity_mps: np.ndarray,
                dt_s: float) -> None:
        """Propagate over ``dt_s`` on the IMU increments."""
        st = self.settings
        omega = np.asarray(delta_angle_rad, float) / dt_s - self.b_g
        force = np.asarray(delta_velocity_mps, float) / dt_s - self.b_a
        R = self.R
        F = error_jacobian(R, force, dt_s)
        acc = R @ force + np.array([0.0, 0.0, GRAVITY_MPS2])
        self.p = self.p + self.v * dt_s + 0.5 * acc * dt_s * dt_s
        self.v = self.v + acc * dt_s
        self.q = quaternion_multiply(self.q, rotation_exp(omega * dt_s))
        self.q /= np.linalg.norm(self.q)
        self.rate_radps, self.force_mps2 = omega, force
        # the increments' noise as EKF2 takes it, (sigma dt)^2; the biases and the wind as
        # random walks, sigma^2 dt
        Q = np.zeros(N_ERROR_STATES)
        Q[TH] = (st.gyro_noise_radps * dt_s) ** 2
        Q[VEL] = (st.accel_noise_mps2 * dt_s) ** 2
        Q[BG] = st.gyro_bias_noise_radps2 ** 2 * dt_s
        Q[BA] = st.accel_bias_noise_mps3 ** 2 * dt_s
        Q[WIND] = st.wind_noise_mps2 ** 2 * dt_s
        Q[BARO] = st.baro_offset_noise_mps ** 2 * dt_s
        Q[MAG] = st.mag_offset_noise_radps ** 2 * dt_s
        self.P = F @ self.P @ F.T + np.diag(Q)
        self.P = 0.5 * (self.P + self.P.T)

    # ------------------------------------------------------------------ updates
    def _update(self, residual: np.ndarray, H: np.ndarray, noise_var: np.ndarray) -> float:
        """Fuse one measurement (residual = measured - predicted); returns its normalized
        innovation squared."""
        S = H @ self.P @ H.T + np.diag(noise_var)
        K = self.P @ H.T @ np.linalg.inv(S)
        dx = K @ residual
        I_KH = np.eye(N_ERROR_STATES) - K @ H
        self.P = I_KH @ self.P @ I_KH.T + K @ np.diag(noise_var) @ K.T   # Joseph form
        self._inject(dx)
        return float(residual @ np.linalg.solve(S, residual))

    def _inject(self, dx: np.ndarray) -> None:
        # R_true = Exp(dtheta) R: the nav-frame error rotates the quaternion from the left
        self.q = quaternion_multiply(rotation_exp(dx[TH]), self.q)
        self.q /= np.linalg.norm(self.q)
        self.v = self.v + dx[VEL]
        self.p = self.p + dx[POS]
        self.b_g = self.b_g + dx[BG]
        self.b_a = self.b_a + dx[BA]
        self.wind = self.wind + dx[WIND]
        self.baro_offset += float(dx[BARO])
        self.mag_offset += float(dx[MAG])

    def fuse_gps(self, position_ned_m, velocity_ned_mps) -> float:
        """Fuse a fix ``gps_latency_s`` old, carried forward by its velocity and the
        estimated acceleration: ``v + a L``, ``p + v L + a L^2 / 2``."""
        st = self.settings
        L = st.gps_latency_s
        acc = self.R @ self.force_mps2 + np.array([0.0, 0.0, GRAVITY_MPS2])
        vel_fix = np.asarray(velocity_ned_mps, float)
        pos = np.asarray(position_ned_m, float) + vel_fix * L + 0.5 * acc * L * L
        vel = vel_fix + acc * L
        H = np.zeros((6, N_ERROR_STATES))
        H[0:3, POS] = np.eye(3)
        H[3:6, VEL] = np.eye(3)
        residual = np.concatenate([pos - self.p, vel - self.v])
        noise = np.concatenate([[st.gps_position_noise_m ** 2, st.gps_position_noise_m ** 2,
                                 st.gps_vertical_noise_m ** 2],
                                np.full(3, st.gps_velocity_noise_mps ** 2)])
        return self._update(residual, H, noise)

    def fuse_altitude(self, altitude_m: float, home_height_m: float = 0.0) -> float:
        H = np.zeros((1, N_ERROR_STATES))
        H[0, POS.start + 2] = -1.0
        H[0, BARO] = 1.0
        residual = np.array([altitude_m - home_height_m - (-self.p[2] + self.baro_offset)])
        return self._update(residual, H, np.array([self.settings.baro_noise_m ** 2]))

    def fuse_airspeed(self, airspeed_mps: float) -> float:
        rel = air_velocity(self.v, self.wind)
        speed = float(np.linalg.norm(rel))
        if speed < 3.0:
            return 0.0
        H = np.zeros((1, N_ERROR_STATES))
        H[0, VEL] = rel / speed
        H[0, WIND] = -rel[:2] / speed
        residual = np.array([airspeed_mps - speed])
        return self._update(residual, H, np.array([self.settings.airspeed_noise_mps ** 2]))

    def fuse_heading(self, heading_rad: float) -> float:
        R = self.R
        psi = math.atan2(R[1, 0], R[0, 0]) + self.mag_offset
        H = np.zeros((1, N_ERROR_STATES))
        H[0, TH] = heading_jacobian(R)
        H[0, MAG] = 1.0
        residual = np.array([math.atan2(math.sin(heading_rad - psi), math.cos(heading_rad - psi))])
        return self._update(residual, H, np.array([self.settings.heading_noise_rad ** 2]))

    def fuse_sideslip(self) -> float:
        """Fuse the synthetic sideslip ``beta = 0`` (module docstring)."""
        H, beta = sideslip_jacobian(self.R, self.v, self.wind)
        if H is None:
            return 0.0
        return self._update(np.array([-beta]), H[None, :],
                            np.array([self.settings.sideslip_noise_rad ** 2]))

    def latest_rate(self, gyro_radps: np.ndarray) -> None:
        """The body rates the autopilot reads: the latest gyro sample less the estimated
        bias (the block's mean rate lags it by half a block, 0.05 s; rate loops read the
        latest sample)."""
        self.rate_radps = np.asarray(gyro_radps, float) - self.b_g

    # ------------------------------------------------------------------ outputs
    def air_state(self) -> dict:
        """What the autopilot and the guidance read, from the estimate (module docstring)."""
        R = self.R
        phi, theta, psi = euler_from_rotation(R)
        air_ned = air_velocity(self.v, self.wind)
        u, v, w = R.T @ air_ned
        p, q, r = self.rate_radps
        return {"u_mps": float(u), "v_mps": float(v), "w_mps": float(w),
                "alpha_rad": math.atan2(w, u), "beta_rad": math.asin(
                    max(-1.0, min(1.0, v / max(np.linalg.norm(air_ned), 1e-6)))),
                "phi_rad": phi, "theta_rad": theta, "psi_rad": psi,
                "p_radps": float(p), "q_radps": float(q), "r_radps": float(r),
                "north_m": float(self.p[0]), "east_m": float(self.p[1]),
                "h_m": float(-self.p[2]), "v_north_mps": float(self.v[0]),
                "v_east_mps": float(self.v[1]), "v_down_mps": float(self.v[2]),
                "airspeed_mps": float(np.linalg.norm(air_ned))}


def air_velocity(v: np.ndarray, wind: np.ndarray) -> np.ndarray:
    """The velocity through the air, NED: ``v - [w_n, w_e, 0]``."""
    return np.asarray(v, float) - np.array([wind[0], wind[1], 0.0])


def heading_jacobian(R: np.ndarray) -> np.ndarray:
    """``d psi / d delta theta`` of ``psi = atan2(R_10, R_00)`` with ``R_true = (I +
    [delta theta]x) R``: ``dR / d delta theta_i = [e_i]x R``."""
    r00, r10 = R[0, 0], R[1, 0]
    out = np.zeros(3)
    for i in range(3):
        e = np.zeros(3)
        e[i] = 1.0
        dR = skew(e) @ R
        out[i] = (r00 * dR[1, 0] - r10 * dR[0, 0]) / (r00 * r00 + r10 * r10)
    return out


def sideslip_jacobian(R: np.ndarray, v: np.ndarray, wind: np.ndarray):
    """``(d beta / d delta x, beta)`` of ``beta = (R' a)_y / |a|``, ``a = v - [w; 0]``
    (module docstring); ``(None, 0)`` below 3 m/s of airspeed."""
    a = air_velocity(v, wind)
    speed = float(np.linalg.norm(a))
    if speed < 3.0:
        return None, 0.0
    b = R.T @ a
    beta = b[1] / speed
    db = np.zeros((3, N_ERROR_STATES))
    db[:, TH] = R.T @ skew(a)
    db[:, VEL] = R.T
    db[:, WIND] = -R.T[:, :2]
    dspeed = np.zeros(N_ERROR_STATES)
    dspeed[VEL] = a / speed
    dspeed[WIND] = -a[:2] / speed
    return db[1] / speed - b[1] * dspeed / speed ** 2, beta
