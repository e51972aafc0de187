"""The sensors of a mini-UAV autopilot, each seeded and at its own rate, from the plant's truth.

Every model takes the truth at the instants it samples and returns what the sensor reports:

* :class:`Imu`: gyroscope and accelerometer at the plant's 100 Hz,

  .. math::

      \\tilde\\omega = (1 + s_g)\\,\\omega + b_g + n_g, \\qquad
      \\tilde f = (1 + s_a)\\,f + b_a + n_a, \\qquad
      b_{k+1} = b_k + \\sigma_b \\sqrt{\\Delta t}\\, w_k,

  with the scale errors ``s`` drawn once per flight (uniform in the datasheet tolerance),
  the biases starting at a draw in the residual after calibration and walking as a random
  walk, and white noise of the datasheet's spectral density over the sample rate,
  ``sigma = N sqrt(f_s)``. The truth is the body rate and the specific force at the CG
  (JSBSim's ``accelerations/a-pilot-*``, which read ``-g cos(theta)`` in level flight).
  :meth:`Imu.increments` sums a block of samples into the delta angle and delta velocity
  an EKF predicts on (PX4's EKF2 does so);
* :class:`Gps`: position and velocity (local NED) at its rate, with white noise and its
  latency: the fix reported at t is the truth at ``t - latency``;
* :class:`Barometer`: altitude with white noise and a slow drift (a first-order
  Gauss-Markov process of the given time constant);
* :class:`PitotAirspeed`: the differential pressure ``q = rho V^2 / 2`` with white noise
  of the sensor's pressure noise and an offset, turned back into airspeed (clipped at 0);
* :class:`Magnetometer`: magnetic heading with white noise and a hard-iron-like constant
  offset.

Each model owns its ``numpy.random.Generator``; :func:`sensor_generators` spawns them from
one seed, so that a flight's sensing is reproduced bit for bit by its seed.
"""

from __future__ import annotations

import math
from collections import deque

import numpy as np

from .parameters import (AirspeedParameters, BaroParameters, GpsParameters, ImuParameters,
                         MagParameters)

__all__ = ["Imu", "Gps", "Barometer", "PitotAirspeed", "Magnetometer", "sensor_generators",
           "SENSOR_NAMES", "AIR_DENSITY_KGPM3"]

#: The order in which :func:`sensor_generators` spawns the sensors' generators.
SENSOR_NAMES = ("imu", "gps", "barometer", "airspeed", "magnetometer")
#: Sea-level ISA density, for the pitot model's pressure (the MH850 flies at 100-300 m).
AIR_DENSITY_KGPM3 = 1.225


def sensor_generators(seed: int) -> dict[str, np.random.Generator]:
    """One independent generator per sensor (:data:`SENSOR_NAMES`), spawned from ``seed``."""
    children = np.random.SeedSequence(int(seed)).spawn(len(SENSOR_NAMES))
    return {name: np.random.default_rng(c) for name, c in zip(SENSOR_NAMES, children)}


class Imu:
    """Gyroscope and accelerometer (module docstring).

    Parameters
    ----------
    params : ImuParameters
    rng : numpy.random.Generator
    dt_s : float
        The sample period (the plant's 0.01 s).
    """

    def __init__(self, params: ImuParameters, rng: np.random.Generator, dt_s: float = 0.01):
        if not dt_s > 0:
            raise ValueError(f"dt_s: expected a positive period, got {dt_s!r}")
        self.params = params
        self.rng = rng
        self.dt_s = float(dt_s)
        rate_hz = 1.0 / self.dt_s
        self._gyro_sigma = params.gyro_noise_density_radps_rthz * math.sqrt(rate_hz)
        self._accel_sigma = params.accel_noise_density_mps2_rthz * math.sqrt(rate_hz)
        self.gyro_scale = rng.uniform(-1, 1, 3) * params.gyro_scale_error
        self.accel_scale = rng.uniform(-1, 1, 3) * params.accel_scale_error
        self.gyro_bias = rng.uniform(-1, 1, 3) * params.gyro_bias_initial_radps
        self.accel_bias = rng.uniform(-1, 1, 3) * params.accel_bias_initial_mps2

    def _walk(self, bias: np.ndarray, sigma: float, n: int) -> np.ndarray:
        """The bias at each of ``n`` samples (random walk), and keep the last."""
        steps = self.rng.standard_normal((n, 3)) * (sigma * math.sqrt(self.dt_s))
        path = bias + np.cumsum(steps, axis=0)
        bias[:] = path[-1]
        return path

    def sample(self, rate_radps: np.ndarray, specific_force_mps2: np.ndarray
               ) -> tuple[np.ndarray, np.ndarray]:
        """Gyro and accelerometer readings (n x 3 each) for ``n`` true samples (n x 3)."""
        w = np.atleast_2d(np.asarray(rate_radps, float))
        f = np.atleast_2d(np.asarray(specific_force_mps2, float))
        if w.shape != f.shape or w.shape[1] != 3:
            raise ValueError(f"imu: expected two n x 3 arrays, got {w.shape} and {f.shape}")
        n = len(w)
        p = self.params
        bg = self._walk(self.gyro_bias, p.gyro_bias_walk_radps_rts, n)
        ba = self._walk(self.accel_bias, p.accel_bias_walk_mps2_rts, n)
        gyro = (1.0 + self.gyro_scale) * w + bg + self.rng.standard_normal((n, 3)) * self._gyro_sigma
        accel = (1.0 + self.accel_scale) * f + ba \
            + self.rng.standard_normal((n, 3)) * self._accel_sigma
        limit_w, limit_f = p.gyro_range_radps, p.accel_range_mps2
        return np.clip(gyro, -limit_w, limit_w), np.clip(accel, -limit_f, limit_f)

    def increments(self, gyro: np.ndarray, accel: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Delta angle (rad) and delta velocity (m/s) of a block of samples, both in the
        body frame at the block's start, with the first-order coning and rotation
        corrections that PX4's IMU down-sampler applies:

        .. math::

            \\Delta\\theta = \\sum_k d\\theta_k + \\tfrac12 \\sum_k \\theta_{k-1} \\times d\\theta_k,
            \\qquad
            \\Delta v = \\sum_k d v_k + \\sum_k (\\theta_{k-1} + \\tfrac12 d\\theta_k) \\times d v_k,

        with ``d theta_k = omega_k dt``, ``d v_k = f_k dt`` and ``theta_{k-1}`` the angle
        accumulated before sample k. Summing the body-frame samples alone (rectangular
        integration) leaves an error of about half the block's rotation times its delta
        velocity: 0.5 m/s^2 of specific force in a roll at 1 rad/s over 0.1 s."""
        d_theta = np.asarray(gyro, float) * self.dt_s
        d_v = np.asarray(accel, float) * self.dt_s
        before = np.cumsum(d_theta, axis=0) - d_theta
        delta_angle = d_theta.sum(axis=0) + 0.5 * np.cross(before, d_theta).sum(axis=0)
        delta_velocity = d_v.sum(axis=0) + np.cross(before + 0.5 * d_theta, d_v).sum(axis=0)
        return delta_angle, delta_velocity


class Gps:
    """Position and velocity in the local NED frame at ``rate_hz`` with latency (module
    docstring). :meth:`truth` stores each plant instant's truth; :meth:`fix` is the fix
    reported at ``time_s`` or None between fixes."""

    def __init__(self, params: GpsParameters, rng: np.random.Generator):
        self.params = params
        self.rng = rng
        self.period_s = 1.0 / params.rate_hz
        self._next_fix_s = 0.0
        self._history: deque = deque()
        # the truth is kept for the latency plus one period
        self._keep_s = params.latency_s + self.period_s + 1e-9

    def truth(self, time_s: float, position_ned_m, velocity_ned_mps) -> None:
        self._history.append((float(time_s), np.array(position_ned_m, float),
                              np.array(velocity_ned_mps, float)))
        while self._history and self._history[0][0] < time_s - self._keep_s:
            self._history.popleft()

    def fix(self, time_s: float):
        """``(position (3,), velocity (3,))`` of the truth ``latency_s`` before ``time_s``
        plus noise, when a fix is due at ``time_s``; else None."""
        if time_s + 1e-9 < self._next_fix_s or not self._history:
            return None
        # fixes on the multiples of the period: the next one after this instant
        self._next_fix_s = (math.floor(time_s / self.period_s + 1e-9) + 1) * self.period_s
        pos, vel = self._truth_at(time_s - self.params.latency_s)
        p = self.params
        sigma_pos = np.array([p.horizontal_sigma_m, p.horizontal_sigma_m, p.vertical_sigma_m])
        return (pos + self.rng.standard_normal(3) * sigma_pos,
                vel + self.rng.standard_normal(3) * p.velocity_sigma_mps)

    def _truth_at(self, wanted_s: float) -> tuple[np.ndarray, np.ndarray]:
        """The truth at ``wanted_s``, interpolated linearly between the stored instants
        around it (the plant's truth arrives once a 0.1 s block; the latency is 0.12 s)."""
        history = self._history
        if wanted_s <= history[0][0]:
            return history[0][1], history[0][2]
        for (t0, p0, v0), (t1, p1, v1) in zip(history, list(history)[1:]):
            if t0 <= wanted_s <= t1:
                a = (wanted_s - t0) / (t1 - t0) if t1 > t0 else 0.0
                return p0 + a * (p1 - p0), v0 + a * (v1 - v0)
        return history[-1][1], history[-1][2]


def _readings_in(rate_hz: float, dt_s: float | None) -> int:
    """How many readings a sensor at ``rate_hz`` makes in ``dt_s`` (one if None)."""
    return 1 if dt_s is None else max(1, int(round(rate_hz * dt_s)))


class Barometer:
    """Barometric altitude: white noise and a first-order Gauss-Markov drift. A sample over
    ``dt_s`` is the average of the ``rate_hz dt_s`` conversions in it, as the autopilots'
    barometer drivers accumulate them between reads: its white noise is ``sigma /
    sqrt(n)``."""

    def __init__(self, params: BaroParameters, rng: np.random.Generator):
        self.params = params
        self.rng = rng
        self.drift_m = float(rng.standard_normal() * params.drift_sigma_m)

    def sample(self, altitude_m: float, dt_s: float) -> float:
        p = self.params
        a = math.exp(-dt_s / p.drift_time_constant_s)
        self.drift_m = a * self.drift_m + math.sqrt(1.0 - a * a) * p.drift_sigma_m \
            * float(self.rng.standard_normal())
        n = _readings_in(p.rate_hz, dt_s)
        return float(altitude_m) + self.drift_m \
            + p.noise_sigma_m / math.sqrt(n) * float(self.rng.standard_normal())


class PitotAirspeed:
    """Airspeed from a differential-pressure sensor (module docstring); over ``dt_s``, the
    average of its ``rate_hz dt_s`` pressure readings."""

    def __init__(self, params: AirspeedParameters, rng: np.random.Generator):
        self.params = params
        self.rng = rng
        self.offset_pa = float(rng.uniform(-1, 1) * params.offset_pa)

    def sample(self, airspeed_mps: float, dt_s: float | None = None) -> float:
        p = self.params
        q = 0.5 * AIR_DENSITY_KGPM3 * float(airspeed_mps) ** 2
        noise = p.noise_pa / math.sqrt(_readings_in(p.rate_hz, dt_s))
        q_meas = q + self.offset_pa + noise * float(self.rng.standard_normal())
        q_meas = min(max(q_meas, 0.0), p.range_pa)
        return math.sqrt(2.0 * q_meas / AIR_DENSITY_KGPM3)


class Magnetometer:
    """Magnetic heading: the true heading plus a constant offset and white noise, wrapped to
    (-pi, pi]; over ``dt_s``, the average of its ``rate_hz dt_s`` readings."""

    def __init__(self, params: MagParameters, rng: np.random.Generator):
        self.params = params
        self.rng = rng
        self.offset_rad = float(rng.uniform(-1, 1) * params.heading_offset_rad)

    def sample(self, heading_rad: float, dt_s: float | None = None) -> float:
        noise = self.params.heading_noise_rad / math.sqrt(
            _readings_in(self.params.rate_hz, dt_s))
        psi = float(heading_rad) + self.offset_rad + noise * float(self.rng.standard_normal())
        return math.atan2(math.sin(psi), math.cos(psi))
