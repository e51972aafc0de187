"""Sensor models (aircraft.sensors): seeded, at their rates, with the datasheets' statistics,
from the plant's truth."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from aircraft.sensors import (AirspeedParameters, BaroParameters, Barometer, Gps,
                              GpsParameters, Imu, ImuParameters, Magnetometer, MagParameters,
                              PitotAirspeed, sensor_generators)

QUIET_IMU = ImuParameters(gyro_scale_error=0.0, accel_scale_error=0.0,
                          gyro_bias_initial_radps=0.0, accel_bias_initial_mps2=0.0,
                          gyro_bias_walk_radps_rts=0.0, accel_bias_walk_mps2_rts=0.0)


def test_the_same_seed_gives_the_same_readings_and_another_seed_others():
    w, f = np.zeros((50, 3)), np.tile([0.0, 0.0, -9.8], (50, 1))
    a = Imu(ImuParameters(), sensor_generators(3)["imu"]).sample(w, f)
    b = Imu(ImuParameters(), sensor_generators(3)["imu"]).sample(w, f)
    c = Imu(ImuParameters(), sensor_generators(4)["imu"]).sample(w, f)
    np.testing.assert_array_equal(a[0], b[0])
    np.testing.assert_array_equal(a[1], b[1])
    assert not np.array_equal(a[0], c[0])


def test_imu_white_noise_is_the_datasheet_density_over_the_rate():
    """sigma = N sqrt(f_s): 0.005 deg/s/sqrt(Hz) at 100 Hz is 0.05 deg/s, the MPU-6000's
    total RMS noise at its 100 Hz filter setting."""
    imu = Imu(QUIET_IMU, np.random.default_rng(0), dt_s=0.01)
    gyro, accel = imu.sample(np.zeros((20000, 3)), np.zeros((20000, 3)))
    assert math.degrees(gyro.std()) == pytest.approx(0.05, rel=0.03)
    assert accel.std() == pytest.approx(400e-6 * 9.80665 * 10.0, rel=0.03)
    assert abs(gyro.mean()) < 3 * gyro.std() / math.sqrt(gyro.size)


def test_imu_bias_walks_with_the_variance_of_a_random_walk():
    params = dataclasses.replace(QUIET_IMU, gyro_noise_density_radps_rthz=0.0,
                                 gyro_bias_walk_radps_rts=0.01)
    finals = []
    for seed in range(300):
        imu = Imu(params, np.random.default_rng(seed), dt_s=0.01)
        imu.sample(np.zeros((100, 3)), np.zeros((100, 3)))          # 1 s
        finals.append(imu.gyro_bias.copy())
    assert np.var(np.array(finals)) == pytest.approx(0.01 ** 2 * 1.0, rel=0.15)


def test_imu_scale_errors_bias_and_range_limits():
    params = dataclasses.replace(QUIET_IMU, gyro_noise_density_radps_rthz=0.0,
                                 accel_noise_density_mps2_rthz=0.0, gyro_scale_error=0.03,
                                 gyro_range_radps=1.0)
    imu = Imu(params, np.random.default_rng(1))
    assert np.all(np.abs(imu.gyro_scale) <= 0.03) and np.any(imu.gyro_scale != 0)
    gyro, _ = imu.sample(np.array([[0.5, -0.5, 5.0]]), np.zeros((1, 3)))
    np.testing.assert_allclose(gyro[0, :2], (1 + imu.gyro_scale[:2]) * [0.5, -0.5])
    assert gyro[0, 2] == 1.0                                       # saturated at the range
    with pytest.raises(ValueError, match="n x 3"):
        imu.sample(np.zeros((3, 2)), np.zeros((3, 2)))


def test_increments_are_the_block_integrals_in_the_start_frame():
    """A steady roll and yaw at 1 and -0.5 rad/s for 0.1 s: the delta velocity is the
    integral of the body specific force rotated into the block's start frame, which the
    plain sum misses by about half the rotation times the delta velocity."""
    from smpc_autopilot.estimation.ekf import quaternion_to_rotation, rotation_exp

    imu = Imu(QUIET_IMU, np.random.default_rng(0), dt_s=0.01)
    rate = np.array([1.0, 0.0, -0.5])
    force = np.array([0.0, 1.0, -9.8])
    # the readings at the samples' midpoints, as the plant's truth of each 0.01 s step
    d_angle, d_velocity = imu.increments(np.tile(rate, (10, 1)), np.tile(force, (10, 1)))
    np.testing.assert_allclose(d_angle, 0.1 * rate, atol=1e-12)    # no coning on one axis
    fine = np.linspace(0.0, 0.1, 10001)
    exact = np.trapezoid([quaternion_to_rotation(rotation_exp(rate * t)) @ force for t in fine],
                     fine, axis=0)
    plain_sum = 0.1 * force
    assert np.max(np.abs(plain_sum - exact)) > 0.04
    np.testing.assert_allclose(d_velocity, exact, atol=2e-3)


def test_gps_reports_at_its_rate_the_truth_of_its_latency_ago():
    params = GpsParameters(horizontal_sigma_m=0.0, vertical_sigma_m=0.0,
                           velocity_sigma_mps=0.0)
    gps = Gps(params, np.random.default_rng(0))
    fixes = []
    for k in range(101):                                            # 1 s at the plant's 100 Hz
        t = 0.01 * k
        gps.truth(t, [10.0 * t, 0.0, -100.0], [10.0, 0.0, 0.0])
        fix = gps.fix(t)
        if fix is not None:
            fixes.append((t, fix))
    times = [t for t, _ in fixes]
    np.testing.assert_allclose(times, [0.0, 0.2, 0.4, 0.6, 0.8, 1.0], atol=1e-9)
    for t, (pos, vel) in fixes[1:]:
        assert pos[0] == pytest.approx(10.0 * (t - 0.12), abs=1e-9)   # 0.12 s old
        np.testing.assert_allclose(vel, [10.0, 0.0, 0.0])


def test_gps_noise_is_its_cep():
    gps = Gps(GpsParameters(), np.random.default_rng(2))
    errors = []
    for k in range(5000):
        gps.truth(0.2 * k, [0.0, 0.0, 0.0], [0.0, 0.0, 0.0])
        fix = gps.fix(0.2 * k)
        errors.append(np.hypot(fix[0][0], fix[0][1]))
    assert np.median(errors) == pytest.approx(2.5, rel=0.05)       # CEP: the median radius


def test_barometer_noise_and_drift():
    baro = Barometer(BaroParameters(), np.random.default_rng(0))
    readings = np.array([baro.sample(100.0, 0.02) for _ in range(50000)])   # 1000 s
    assert np.std(np.diff(readings)) == pytest.approx(0.10 * math.sqrt(2), rel=0.05)
    assert abs(np.mean(readings) - 100.0) < 2.0


def test_pitot_airspeed_from_its_pressure_and_its_limits():
    quiet = AirspeedParameters(noise_pa=0.0, offset_pa=0.0)
    pitot = PitotAirspeed(quiet, np.random.default_rng(0))
    assert pitot.sample(13.5) == pytest.approx(13.5)
    assert pitot.sample(0.0) == 0.0
    noisy = PitotAirspeed(AirspeedParameters(), np.random.default_rng(0))
    readings = np.array([noisy.sample(13.5) for _ in range(5000)])
    # dV = dq / (rho V): 2.1 Pa of noise is 0.13 m/s at 13.5 m/s
    assert np.std(readings) == pytest.approx(2.0 * 2 * 6894.76 / 13108 / (1.225 * 13.5),
                                             rel=0.1)


def test_a_block_sample_averages_the_readings_at_the_sensors_rate():
    """Over a 0.1 s block: the barometer's 5 conversions at 50 Hz, the pitot's 10 readings
    at 100 Hz, the magnetometer's 8 (7.5) at 75 Hz; white noise sigma / sqrt(n)."""
    baro = Barometer(BaroParameters(drift_sigma_m=0.0), np.random.default_rng(0))
    assert np.std([baro.sample(100.0, 0.1) for _ in range(20000)]) == pytest.approx(
        0.10 / math.sqrt(5), rel=0.03)
    mag = Magnetometer(MagParameters(heading_offset_rad=0.0), np.random.default_rng(0))
    assert np.std([mag.sample(0.0, 0.1) for _ in range(20000)]) == pytest.approx(
        math.radians(1.0) / math.sqrt(8), rel=0.03)
    pitot = PitotAirspeed(AirspeedParameters(offset_pa=0.0), np.random.default_rng(0))
    one, block = (np.std([pitot.sample(13.5, dt) for _ in range(20000)]) for dt in (None, 0.1))
    assert block == pytest.approx(one / math.sqrt(10), rel=0.05)


def test_magnetometer_wraps_the_heading():
    mag = Magnetometer(MagParameters(heading_noise_rad=0.0, heading_offset_rad=0.0),
                       np.random.default_rng(0))
    assert mag.sample(math.pi + 0.1) == pytest.approx(-math.pi + 0.1)


@pytest.mark.parametrize("cls,field,value", [
    (ImuParameters, "gyro_noise_density_radps_rthz", -1.0), (ImuParameters, "gyro_range_radps", 0.0),
    (GpsParameters, "rate_hz", 0.0), (GpsParameters, "latency_s", 2.0),
    (BaroParameters, "drift_time_constant_s", 0.0), (AirspeedParameters, "range_pa", math.nan),
    (MagParameters, "rate_hz", -5.0)])
def test_a_parameter_out_of_range_is_refused_naming_it(cls, field, value):
    with pytest.raises(ValueError, match=field):
        cls(**{field: value})


def test_the_plant_gives_the_imu_its_truth_at_every_step():
    """Level trimmed flight: the specific force is about -g cos(theta) along z and
    g sin(theta) along x, the rates about zero, one row per 0.01 s step."""
    from aircraft.plant import Plant, PlantSettings

    plant = Plant(PlantSettings())
    with pytest.raises(RuntimeError, match="record_imu"):
        plant.imu_truth()
    plant.record_imu()
    plant.run(plant.trim_command, 10)
    rates, force = plant.imu_truth()
    assert rates.shape == force.shape == (10, 3)
    theta = plant.state.theta_rad
    np.testing.assert_allclose(force[-1], [9.80665 * math.sin(theta), 0.0,
                                           -9.80665 * math.cos(theta)], atol=0.05)
    assert np.abs(rates).max() < 1e-3
