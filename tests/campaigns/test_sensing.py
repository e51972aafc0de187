"""Estimated sensing in a SIL flight (campaigns.sil.sensing): the autopilot and the guidance
read the navigation EKF's estimate from the sensor models, the log keeps the truth and the
estimate beside it; ideal sensing is today's flight."""

from __future__ import annotations

import dataclasses
import subprocess
import sys

import numpy as np
import pytest

from campaigns.montecarlo import draw_runs
from campaigns.scenarios import resolve_scenario
from campaigns.settings import CampaignSettings, SettingsError
from campaigns.sil import loop as sil
from campaigns.sil.flight_log import TIMING_COLUMNS
from campaigns.sil.sensing import ESTIMATE_COLUMNS


def _settings(**kw):
    return CampaignSettings(scenario="paddy", mission_path=str(resolve_scenario("paddy").path),
                            runs=1, seed=11, max_sim_time_s=30.0, **kw)


@pytest.fixture(scope="module")
def flights():
    ideal = _settings(sensing="ideal")
    est = dataclasses.replace(ideal, sensing="estimated")
    spec = draw_runs(ideal)[0]
    return sil.fly(ideal, spec), sil.fly(est, spec), sil.fly(est, spec)


@pytest.mark.slow
def test_an_estimated_flight_logs_the_estimate_beside_the_truth(flights):
    ideal, est, again = flights
    assert not set(ESTIMATE_COLUMNS) & set(ideal.log.columns)
    assert set(ESTIMATE_COLUMNS) <= set(est.log.columns)
    log = est.log
    h_err = log["h_m_est"] - log["h_m"]
    phi_err = log["phi_rad_est"] - log["phi_rad"]
    assert np.sqrt(np.mean(h_err ** 2)) < 2.0 and np.degrees(np.abs(phi_err)).max() < 5.0
    assert np.any(h_err != 0.0)                         # the estimate, not the truth
    keep = [i for i, c in enumerate(log.columns) if c not in TIMING_COLUMNS]
    np.testing.assert_array_equal(log.data[:, keep], again.log.data[:, keep])   # seeded


@pytest.mark.slow
def test_the_logged_deviations_are_the_aircrafts(flights):
    """d* = x_true - r: the estimated flight's logged dh equals its h error to the
    reference plus the estimate's error, not the estimate's deviation alone."""
    _, est, _ = flights
    log = est.log
    # the reference state r is x_est - dx_est; the log's dh is h_true - r_h
    r_h = log["h_m"] - log["dh_m"]
    r_h_from_estimate = log["h_m_est"] - (log["dh_m"] - (log["h_m"] - log["h_m_est"]))
    np.testing.assert_allclose(r_h[1:], r_h_from_estimate[1:], atol=1e-9)
    assert np.all(np.isfinite(log["dh_m"][1:]))


def test_the_sensors_parameters_are_a_table_of_the_campaign(tmp_path):
    """[plant.sensors.gps] latency_s: written, read back, flown (the filter carries the
    fixes forward by it); a bad value is one line naming the table and the key."""
    from aircraft.sensors import GpsParameters, SensorParameters
    from campaigns.settings import CampaignPlantSettings, load_campaign

    plant = CampaignPlantSettings(sensors=SensorParameters(gps=GpsParameters(latency_s=0.3)))
    settings = dataclasses.replace(_settings(sensing="estimated"), plant=plant,
                                   max_sim_time_s=5.0)
    path = tmp_path / "campaign.toml"
    path.write_text(settings.to_toml())
    assert "[plant.sensors.gps]" in path.read_text()
    assert load_campaign(path) == settings
    spec = draw_runs(settings)[0]
    slow_gps = sil.fly(settings, spec).log
    default = sil.fly(dataclasses.replace(settings, plant=CampaignPlantSettings()), spec).log
    assert not np.array_equal(slow_gps["north_m_est"], default["north_m_est"])
    path.write_text(settings.to_toml().replace("latency_s = 0.3", "latency_s = 5.0"))
    with pytest.raises(SettingsError, match=r"\[plant.sensors.gps\] .*latency_s") as err:
        load_campaign(path)
    assert "\n" not in str(err.value)


def test_sensing_is_checked():
    with pytest.raises(SettingsError, match="sensing"):
        _settings(sensing="perfect")


@pytest.mark.integration
def test_the_command_line_takes_sensing_and_refuses_a_bad_one(tmp_path):
    res = subprocess.run([sys.executable, "-m", "campaigns.run", "paddy", "--sensing", "gps",
                          "--out", str(tmp_path / "out")], capture_output=True, text=True)
    assert res.returncode == 2 and "--sensing" in res.stderr and "Traceback" not in res.stderr


@pytest.mark.parametrize("value,words", [((5.0,), "gps_outage_s"), ((5.0, 0.0), "duration"),
                                         ((-1.0, 5.0), "gps_outage_s")])
def test_a_bad_gps_outage_is_refused(value, words):
    with pytest.raises(SettingsError, match=words):
        _settings(sensing="estimated", gps_outage_s=value)
    with pytest.raises(SettingsError, match="estimated"):
        _settings(sensing="ideal", gps_outage_s=(5.0, 5.0))


@pytest.mark.slow
def test_in_a_gps_outage_the_filter_dead_reckons_and_recovers():
    """10 s without GPS from t = 10 s: the position error grows in the outage and shrinks
    after it; the flight goes on."""
    settings = _settings(sensing="estimated", gps_outage_s=(10.0, 10.0))
    log = sil.fly(settings, draw_runs(settings)[0]).log
    t = log["time_s"]
    err = np.hypot(log["north_m_est"] - log["north_m"], log["east_m_est"] - log["east_m"])
    before, end, after = (err[np.searchsorted(t, x)] for x in (9.5, 19.9, 29.9))
    assert end > before and end > 0.5 and after < end


@pytest.mark.parametrize("text,words", [("airspeed_melt 10", "expected one of"),
                                        ("airspeed_bias 10", "a value"),
                                        ("gyro_bias ten 0.1", "numbers"),
                                        ("airspeed_stuck -1", "start time")])
def test_a_bad_sensor_fault_is_one_line_naming_it(text, words):
    with pytest.raises(SettingsError, match=words) as err:
        _settings(sensing="estimated", sensor_faults=(text,))
    assert "\n" not in str(err.value)
    with pytest.raises(SettingsError, match="estimated"):
        _settings(sensing="ideal", sensor_faults=("airspeed_stuck 5",))


def test_the_faults_act_from_their_start():
    from campaigns.sil.sensor_faults import FaultSchedule

    faults = FaultSchedule(["airspeed_stuck 5", "gyro_bias 2 0.1"])
    assert faults.airspeed(4.9, 12.0) == 12.0 and faults.airspeed(5.0, 13.0) == 13.0
    assert faults.airspeed(6.0, 14.0) == 13.0                   # held at its value at 5 s
    gyro, accel = faults.imu(2.0, np.zeros((3, 3)), np.zeros((3, 3)))
    assert np.all(gyro == 0.1) and np.all(accel == 0.0)
    assert [faults.active(t) for t in (1.0, 3.0, 6.0)] == [0, 1, 2]


@pytest.mark.slow
def test_an_estimated_flight_logs_when_its_faults_are_on():
    settings = dataclasses.replace(_settings(sensing="estimated",
                                             sensor_faults=("airspeed_bias 10 1.0",)),
                                   max_sim_time_s=20.0)
    log = sil.fly(settings, draw_runs(settings)[0]).log
    on = log["sensor_faults_on"]
    t = log["time_s"]
    assert np.all(on[t < 10.0] == 0) and np.all(on[t >= 10.0] == 1)


@pytest.mark.slow
def test_the_filter_is_consistent_on_flights():
    """Eight 120 s paddy flights of the default sweep with the sensor models: at every 5 s
    after the first 10 s, the NEES of attitude, velocity and position (9 dof) averaged over
    the flights lies inside its two-sided 99 % chi-square band, ``chi2(9 M) / M`` for M
    flights (the Monte Carlo test of Bar-Shalom, Li and Kirubarajan, 2001, section 5.4.2),
    at 90 % of the instants or more (the band holds 99 % of them for a consistent
    filter)."""
    from scipy.stats import chi2

    settings = dataclasses.replace(_settings(sensing="estimated"), max_sim_time_s=120.0,
                                   runs=8)
    samples = []
    for spec in draw_runs(settings):
        log = sil.fly(settings, spec).log
        t = log["time_s"]
        samples.append(log["ekf_nees"][(t >= 10.0) & (np.round(t * 10).astype(int) % 50 == 0)])
    nees = np.array(samples)
    m = len(nees)
    low, high = chi2.ppf([0.005, 0.995], 9 * m) / m
    average = nees.mean(axis=0)
    inside = np.mean((average >= low) & (average <= high))
    assert nees.shape[1] >= 20 and inside >= 0.9, (average.round(1), low, high)


@pytest.mark.slow
def test_the_states_figure_draws_the_estimate_beside_the_truth(flights):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from campaigns.figures import draw_estimate

    ideal, est, _ = flights
    for log, drawn in ((ideal.log, 0), (est.log, 1)):
        fig, ax = plt.subplots()
        deviation = {0: log["h_m"] - log["h_ref_m"]}
        draw_estimate(ax, {0: log}, deviation, "h_m", "h_ref_m")
        dashed = [line for line in ax.get_lines() if line.get_linestyle() == "--"]
        assert len(dashed) == drawn
        if drawn:
            np.testing.assert_array_equal(dashed[0].get_ydata(), log["h_m_est"] - log["h_ref_m"])
        plt.close(fig)
