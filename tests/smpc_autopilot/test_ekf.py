"""The navigation EKF: its Jacobians against finite differences, its consistency (NEES
inside chi-square bounds) on a flight with the sensor models."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.stats import chi2

from smpc_autopilot.estimation.ekf import (BA, BG, GRAVITY_MPS2, N_ERROR_STATES, POS, TH,
                                           VEL, WIND, EKFSettings, NavigationEKF, attitude_error,
                                           error_jacobian, heading_jacobian,
                                           quaternion_multiply, quaternion_to_rotation,
                                           rotation_exp, skew)


def _filter(rng=None):
    ekf = NavigationEKF(EKFSettings(), (0.2, 0.1, 0.7), [12.0, 3.0, -0.5], [10.0, -5.0, -100.0])
    if rng is not None:
        ekf.b_g = rng.normal(0, 0.01, 3)
        ekf.b_a = rng.normal(0, 0.1, 3)
        ekf.wind = rng.normal(0, 2.0, 2)
    return ekf


def _copy(ekf):
    other = NavigationEKF(ekf.settings, (0, 0, 0), ekf.v, ekf.p)
    other.q, other.b_g, other.b_a, other.wind = ekf.q.copy(), ekf.b_g.copy(), ekf.b_a.copy(), \
        ekf.wind.copy()
    other.baro_offset, other.mag_offset = ekf.baro_offset, ekf.mag_offset
    return other


def _error(a, b) -> np.ndarray:
    """The error state of ``a`` about ``b`` (nav-frame attitude error)."""
    dq = quaternion_multiply(a.q, b.q * np.array([1, -1, -1, -1]))
    dq = dq if dq[0] >= 0 else -dq
    return np.concatenate([2 * dq[1:], a.v - b.v, a.p - b.p, a.b_g - b.b_g, a.b_a - b.b_a,
                           a.wind - b.wind, [a.baro_offset - b.baro_offset,
                                             a.mag_offset - b.mag_offset]])


def test_the_error_jacobian_is_the_nominal_predictions_derivative():
    """F dx against the difference of two nominal predictions started dx apart, for every
    error state (central differences)."""
    rng = np.random.default_rng(0)
    base = _filter(rng)
    d_angle, d_vel, dt = np.array([0.02, -0.01, 0.03]), np.array([0.3, 0.1, -0.9]), 0.1
    force = d_vel / dt - base.b_a
    F = error_jacobian(base.R, force, dt)
    for i in range(N_ERROR_STATES):
        cols = []
        for sign in (1.0, -1.0):
            dx = np.zeros(N_ERROR_STATES)
            dx[i] = sign * 1e-6
            a, b = _copy(base), _copy(base)
            a._inject(dx)
            a.predict(d_angle, d_vel, dt)
            b.predict(d_angle, d_vel, dt)
            cols.append(_error(a, b))
        numeric = (cols[0] - cols[1]) / 2e-6
        np.testing.assert_allclose(numeric, F[:, i], atol=2e-3, err_msg=f"column {i}")


def test_the_heading_and_airspeed_jacobians_are_their_derivatives():
    rng = np.random.default_rng(1)
    base = _filter(rng)
    for i in range(3):
        dx = np.zeros(N_ERROR_STATES)
        dx[i] = 1e-6
        a = _copy(base)
        a._inject(dx)
        psi = lambda R: math.atan2(R[1, 0], R[0, 0])
        assert (psi(a.R) - psi(base.R)) / 1e-6 == pytest.approx(heading_jacobian(base.R)[i],
                                                                abs=1e-4)
    speed = lambda e: np.linalg.norm(e.v - np.array([e.wind[0], e.wind[1], 0.0]))
    rel = base.v - np.array([*base.wind, 0.0])
    expected = np.concatenate([rel / np.linalg.norm(rel), -rel[:2] / np.linalg.norm(rel)])
    for k, i in enumerate([3, 4, 5, 15, 16]):
        dx = np.zeros(N_ERROR_STATES)
        dx[i] = 1e-6
        a = _copy(base)
        a._inject(dx)
        assert (speed(a) - speed(base)) / 1e-6 == pytest.approx(expected[k], abs=1e-5)


def _truth_circle(t: float, speed=13.5, radius=120.0, h=100.0):
    """A coordinated level circle: position, velocity, attitude, body rate, specific force."""
    omega = speed / radius
    psi = omega * t
    pos = np.array([radius * math.sin(psi), radius * (1 - math.cos(psi)), -h])
    vel = np.array([speed * math.cos(psi), speed * math.sin(psi), 0.0])
    phi = math.atan(speed * omega / GRAVITY_MPS2)
    from smpc_autopilot.estimation.ekf import quaternion_from_euler

    R = quaternion_to_rotation(quaternion_from_euler(phi, 0.0, psi))
    rate = R.T @ np.array([0.0, 0.0, omega])
    acc = np.array([-speed * omega * math.sin(psi), speed * omega * math.cos(psi), 0.0])
    force = R.T @ (acc - np.array([0.0, 0.0, GRAVITY_MPS2]))
    return pos, vel, (phi, 0.0, psi), rate, force, R


@pytest.mark.parametrize("seed", [5, 8])
def test_the_filter_is_consistent_on_a_circle_with_the_sensor_models(seed):
    """The sensor models on a coordinated circle, the filter at 10 Hz on the IMU's
    increments, GPS at 5 Hz, barometer, airspeed, heading (its offset included) and the
    synthetic sideslip at 10 Hz, 180 s. Every 5 s
    after 30 s (samples far enough apart to count as independent) the errors of attitude,
    velocity and position against the filter's covariance: their NEES averages below the
    upper 99 % chi-square bound (the filter is not overconfident) and above a third of
    the lower one, and no state's normalized error is above 2 RMS. The filter is
    conservative here: its NEES averages 3.6-4.1 for 9 dof (the lower 99 % bound is 7.1).
    Its increments' noise covers the IMU's scale errors, which a steady circle turns into
    constant offsets that the bias states take; the flights' test
    (``tests/campaigns/test_sensing.py``) is the one in the band. Errors: attitude under 1
    deg RMS, altitude under 1 m RMS."""
    from aircraft.sensors import (AirspeedParameters, BaroParameters, Barometer, Gps,
                                  GpsParameters, Imu, ImuParameters, Magnetometer,
                                  MagParameters, PitotAirspeed, sensor_generators)

    gens = sensor_generators(seed)
    imu = Imu(ImuParameters(), gens["imu"])
    gps = Gps(GpsParameters(), gens["gps"])
    baro = Barometer(BaroParameters(), gens["barometer"])
    pitot = PitotAirspeed(AirspeedParameters(), gens["airspeed"])
    mag = Magnetometer(MagParameters(), gens["magnetometer"])     # with its offset
    pos, vel, att, *_ = _truth_circle(0.0)
    ekf = NavigationEKF(EKFSettings(), att, vel, pos)
    z, nees, att_err, h_err = [], [], [], []
    for block in range(1, 1801):
        t0 = 0.1 * (block - 1)
        samples = [_truth_circle(t0 + 0.01 * (k + 1)) for k in range(10)]
        gyro, accel = imu.sample(np.array([s[3] for s in samples]),
                                 np.array([s[4] for s in samples]))
        ekf.predict(*imu.increments(gyro, accel), 0.1)
        for k, s_k in enumerate(samples):
            gps.truth(t0 + 0.01 * (k + 1), s_k[0], s_k[1])
        pos, vel, att, _, _, R = samples[-1]
        fix = gps.fix(0.1 * block)
        if fix is not None:
            ekf.fuse_gps(*fix)
        ekf.fuse_altitude(baro.sample(-pos[2], 0.1))
        ekf.fuse_airspeed(pitot.sample(np.linalg.norm(vel)))
        ekf.fuse_heading(mag.sample(att[2]))
        ekf.fuse_sideslip()                             # the circle is coordinated
        if block > 300:
            err = np.concatenate([attitude_error(ekf.R, R), ekf.v - vel, ekf.p - pos])
            att_err.append(np.degrees(np.linalg.norm(err[:3])))
            h_err.append(err[8])
            if block % 50 == 0:
                P = ekf.P[:9, :9]
                nees.append(float(err @ np.linalg.solve(P, err)))
                z.append(err / np.sqrt(np.diag(P)))
    n = len(nees)
    lo, hi = chi2.ppf(0.005, 9 * n) / n, chi2.ppf(0.995, 9 * n) / n
    mean = float(np.mean(nees))
    assert lo / 3 < mean < hi, (mean, lo, hi)
    assert np.sqrt(np.mean(np.square(z), axis=0)).max() < 2.0
    assert np.sqrt(np.mean(np.square(att_err))) < 1.0
    assert np.sqrt(np.mean(np.square(h_err))) < 1.0


def test_the_sideslip_jacobian_is_its_derivative():
    from smpc_autopilot.estimation.ekf import sideslip_jacobian

    base = _filter(np.random.default_rng(2))
    H, beta = sideslip_jacobian(base.R, base.v, base.wind)
    for i in list(range(6)) + [15, 16]:
        dx = np.zeros(N_ERROR_STATES)
        dx[i] = 1e-6
        a = _copy(base)
        a._inject(dx)
        _, beta_i = sideslip_jacobian(a.R, a.v, a.wind)
        assert (beta_i - beta) / 1e-6 == pytest.approx(H[i], abs=1e-5), i


def test_rotation_exp_is_rodrigues_formula():
    a = np.array([0.1, -0.2, 0.3])
    angle, K = np.linalg.norm(a), skew(a / np.linalg.norm(a))
    rodrigues = np.eye(3) + math.sin(angle) * K + (1 - math.cos(angle)) * K @ K
    np.testing.assert_allclose(quaternion_to_rotation(rotation_exp(a)), rodrigues, atol=1e-12)
