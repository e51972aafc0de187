"""What the autopilot and the guidance read in a SIL flight: the plant's true state
(``sensing = "ideal"``, the paper's setting) or the navigation EKF's estimate from the sensor
models (``sensing = "estimated"``).

:class:`EstimatedSensing` samples every sensor of :mod:`aircraft.sensors` from the plant's
truth each 0.1 s block (the IMU at every 0.01 s step of the block, through
``Plant.record_imu``; GPS at 5 Hz with its latency; barometer, pitot and magnetometer as the
average of their readings in the block, at their own rates), runs
:class:`~smpc_autopilot.estimation.NavigationEKF` on them (prediction on the block's IMU
increments, then the updates) and returns the plant state with the estimated
fields in place of the true ones (:data:`ESTIMATED_FIELDS`); the flight's log keeps the
truth and writes the estimate beside it. The filter starts at the true state, as after an
alignment on the ground; the sensors are seeded from the run's seed.
"""

from __future__ import annotations

import numpy as np

__all__ = ["EstimatedSensing", "ESTIMATED_FIELDS", "ESTIMATE_COLUMNS", "make_sensing",
           "estimate_values", "true_deviations"]

#: The state fields the estimate replaces.
ESTIMATED_FIELDS = ("u_mps", "v_mps", "w_mps", "alpha_rad", "beta_rad", "theta_rad",
                    "q_radps", "h_m", "p_radps", "r_radps", "phi_rad", "psi_rad", "north_m",
                    "east_m", "airspeed_mps", "v_north_mps", "v_east_mps", "v_down_mps")


class EstimatedSensing:
    """Sensors and the EKF of one flight (module docstring).

    Parameters
    ----------
    plant : aircraft.plant.Plant
        The flight's plant, at its start.
    seed : int
        The sensors' seed.
    block_s : float
        The SIL loop's block (0.1 s).
    gps_outage_s : (start, duration), optional
        A window without GPS fixes.
    sensor_faults : tuple of str, optional
        ``"KIND AT [VALUE]"`` faults (:mod:`campaigns.sil.sensor_faults`).
    sensors : aircraft.sensors.SensorParameters, optional
        Every sensor's parameters (``[plant.sensors]``); the datasheet defaults if None.
    """

    def __init__(self, plant, seed: int, block_s: float, gps_outage_s: tuple = (),
                 sensor_faults: tuple = (), sensors=None):
        from aircraft.sensors import (Barometer, Gps, Imu, Magnetometer, PitotAirspeed,
                                      SensorParameters, sensor_generators)
        from campaigns.sil.sensor_faults import FaultSchedule
        from smpc_autopilot.estimation import EKFSettings, NavigationEKF

        params = sensors if sensors is not None else SensorParameters()
        gens = sensor_generators(seed)
        self.imu = Imu(params.imu, gens["imu"], dt_s=plant.dt_s)
        self.gps = Gps(params.gps, gens["gps"])
        self.baro = Barometer(params.barometer, gens["barometer"])
        self.pitot = PitotAirspeed(params.airspeed, gens["airspeed"])
        self.mag = Magnetometer(params.magnetometer, gens["magnetometer"])
        self.block_s = float(block_s)
        #: (start, end) of the GPS outage, s (none: an empty window)
        self.outage = ((gps_outage_s[0], gps_outage_s[0] + gps_outage_s[1]) if gps_outage_s
                       else (0.0, 0.0))
        self.faults = FaultSchedule(sensor_faults)
        plant.record_imu()
        s = plant.state
        # the autopilot knows its receiver's lag (ArduPilot's GPS drivers report it)
        self.ekf = NavigationEKF(EKFSettings(gps_latency_s=params.gps.latency_s),
                                 (s.phi_rad, s.theta_rad, s.psi_rad),
                                 [s.v_north_mps, s.v_east_mps, s.v_down_mps],
                                 [s.north_m, s.east_m, -s.h_m])
        self.gps.truth(s.time_s, [s.north_m, s.east_m, -s.h_m],
                       [s.v_north_mps, s.v_east_mps, s.v_down_mps])
        self.ekf.rate_radps = np.array([s.p_radps, s.q_radps, s.r_radps])
        self._estimate = self._replace(s)
        self.nees = navigation_nees(self.ekf, s)

    def update(self, plant, s) -> None:
        """Sense the block just flown (``s`` the plant's state at its end) and filter."""
        rates, force = plant.imu_truth()
        gyro = None
        if len(rates):
            gyro, accel = self.faults.imu(s.time_s, *self.imu.sample(rates, force))
            d_angle, d_velocity = self.imu.increments(gyro, accel)
            self.ekf.predict(d_angle, d_velocity, len(rates) * self.imu.dt_s)
        self.gps.truth(s.time_s, [s.north_m, s.east_m, -s.h_m],
                       [s.v_north_mps, s.v_east_mps, s.v_down_mps])
        fix = self.gps.fix(s.time_s)
        if fix is not None and not self.outage[0] <= s.time_s < self.outage[1]:
            self.ekf.fuse_gps(*fix)
        self.ekf.fuse_altitude(self.baro.sample(s.h_m, self.block_s))
        airspeed = self.pitot.sample(s.airspeed_mps, self.block_s)
        self.ekf.fuse_airspeed(self.faults.airspeed(s.time_s, airspeed))
        self.ekf.fuse_heading(self.mag.sample(s.psi_rad, self.block_s))
        self.ekf.fuse_sideslip()
        if gyro is not None:
            self.ekf.latest_rate(gyro[-1])
        self._estimate = self._replace(s)
        self.nees = navigation_nees(self.ekf, s)

    def _replace(self, s):
        est = self.ekf.air_state()
        return s._replace(**{name: est[name] for name in ESTIMATED_FIELDS})

    def estimate(self):
        """The plant state with the estimated fields (:data:`ESTIMATED_FIELDS`)."""
        return self._estimate


def make_sensing(settings, spec, plant, block_s: float):
    """The flight's sensing: None for ``sensing = "ideal"`` (the true state), else the
    estimated one (:class:`EstimatedSensing`, seeded from the run's seed)."""
    if getattr(settings, "sensing", "ideal") == "ideal":
        return None
    return EstimatedSensing(plant, int(spec.seed), block_s,
                            tuple(getattr(settings, "gps_outage_s", ())),
                            tuple(getattr(settings, "sensor_faults", ())),
                            getattr(getattr(settings, "plant", None), "sensors", None))


#: The estimate's columns in an estimated flight's log, after the others: the estimated
#: value of each, under the true state's column name with ``_est``.
ESTIMATE_FIELDS = ("u_mps", "alpha_rad", "theta_rad", "q_radps", "h_m", "v_mps", "p_radps",
                   "r_radps", "phi_rad", "psi_rad", "north_m", "east_m", "airspeed_mps")
ESTIMATE_COLUMNS = tuple(f"{name}_est" for name in ESTIMATE_FIELDS) + ("ekf_nees",
                                                                        "sensor_faults_on")


def estimate_values(nav, nees: float, faults_on: int = 0) -> tuple:
    """The values of :data:`ESTIMATE_COLUMNS`: an estimated state's, then the filter's NEES
    at that instant (:func:`navigation_nees`) and how many sensor faults are on."""
    return tuple(getattr(nav, name) for name in ESTIMATE_FIELDS) + (float(nees),
                                                                    float(faults_on))


def navigation_nees(ekf, truth) -> float:
    """The normalized estimation error squared of attitude, velocity and position (9 dof)
    against the filter's covariance: ``e' P^-1 e``, the attitude error the small rotation
    ``R_est R_true'`` in the navigation frame (the filter's own error convention)."""
    from smpc_autopilot.estimation.ekf import (attitude_error, quaternion_from_euler,
                                               quaternion_to_rotation)

    R_true = quaternion_to_rotation(quaternion_from_euler(truth.phi_rad, truth.theta_rad,
                                                          truth.psi_rad))
    err = np.concatenate([attitude_error(ekf.R, R_true), ekf.v - [truth.v_north_mps, truth.v_east_mps,
                                          truth.v_down_mps],
                          ekf.p - [truth.north_m, truth.east_m, -truth.h_m]])
    return float(err @ np.linalg.solve(ekf.P[:9, :9], err))


def true_deviations(out, truth, nav):
    """The autopilot's output with each loop's ``dx`` taken from the true state: the
    autopilot regulated ``x_est - r``, the log keeps ``x_true - r = dx + (x_true - x_est)``
    (Table III bounds the aircraft's deviation, not the estimate's)."""
    recs = []
    for rec, x_true, x_est in ((out.longitudinal, truth.longitudinal, nav.longitudinal),
                               (out.lateral, truth.lateral, nav.lateral)):
        if rec.dx:
            rec = rec._replace(dx=tuple((np.asarray(rec.dx) + (x_true - x_est)).tolist()))
        recs.append(rec)
    return type(out)(command=out.command, longitudinal=recs[0], lateral=recs[1])
