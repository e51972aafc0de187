"""The vehicle's telemetry streams: what is reported of one instant, when each message is
sent, and the wall-clock pacing of a flight.

Streams, by simulated time while it flies (:meth:`TelemetryStreams.publish`):

* 1 Hz: ``HEARTBEAT`` (ArduPlane custom modes, :mod:`campaigns.telemetry.modes`),
  ``CURRENT_MODE``, ``SYS_STATUS`` (sensor bits below), ``BATTERY_STATUS`` (voltage,
  current, consumed charge and energy, remaining % and time), ``GPS_RAW_INT`` (3D fix),
  ``SYSTEM_TIME``, ``MISSION_CURRENT``; every 5 s ``HOME_POSITION``;
* 10 Hz: ``ATTITUDE``, ``GLOBAL_POSITION_INT``, ``VFR_HUD``, ``NAV_CONTROLLER_OUTPUT``
  (the guidance's own cross-track error, distance and bearing to where it is going);
* on change: ``MISSION_CURRENT`` when the target waypoint changes, ``MISSION_ITEM_REACHED``
  when a waypoint is reached.

While it waits for a mission (no flight, :meth:`TelemetryStreams.idle`): heartbeat and
``SYS_STATUS`` at 1 Hz of wall time, state ``STANDBY``, disarmed. On request:
``AUTOPILOT_VERSION``, ``AVAILABLE_MODES``, ``HOME_POSITION``, ``MISSION_CURRENT``.

``SYS_STATUS``: present and enabled are the simulated sensors and control loops (gyro,
accelerometer, magnetometer, barometer, airspeed, GPS, AHRS, rate, attitude, heading,
altitude and position control, motor, battery); healthy are those, and the checks that
are not failing although nothing is there to fail them (geofence, terrain, logging), as
ground stations read a cleared health bit as a failure: MAVProxy's fence module says
"fence breach" when the geofence bit is not healthy.

Units are those of the MAVLink common definitions: degE7, mm, cm/s, cdeg, mV, cA, %.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

from campaigns.sil.flight_modes import FlightMode
from campaigns.telemetry import missions
from campaigns.telemetry.failsafes import battery_stage
from campaigns.telemetry.mavlink import mavlink
from campaigns.telemetry.modes import CUSTOM_MODES, MODE_NAMES, STANDARD_MODES, base_mode

__all__ = ["Pacer", "TelemetrySample", "TelemetryStreams"]

_HOME_EVERY_S = 5.0
#: ``BATTERY_STATUS``'s charge state of each battery stage (:func:`battery_stage`).
_CHARGE_STATES = (mavlink.MAV_BATTERY_CHARGE_STATE_OK, mavlink.MAV_BATTERY_CHARGE_STATE_LOW,
                  mavlink.MAV_BATTERY_CHARGE_STATE_CRITICAL)
_SENSORS = (mavlink.MAV_SYS_STATUS_SENSOR_3D_GYRO | mavlink.MAV_SYS_STATUS_SENSOR_3D_ACCEL
            | mavlink.MAV_SYS_STATUS_SENSOR_3D_MAG
            | mavlink.MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE
            | mavlink.MAV_SYS_STATUS_SENSOR_DIFFERENTIAL_PRESSURE
            | mavlink.MAV_SYS_STATUS_SENSOR_GPS | mavlink.MAV_SYS_STATUS_AHRS
            | mavlink.MAV_SYS_STATUS_SENSOR_BATTERY)
_CONTROL = (mavlink.MAV_SYS_STATUS_SENSOR_ANGULAR_RATE_CONTROL
            | mavlink.MAV_SYS_STATUS_SENSOR_ATTITUDE_STABILIZATION
            | mavlink.MAV_SYS_STATUS_SENSOR_YAW_POSITION
            | mavlink.MAV_SYS_STATUS_SENSOR_Z_ALTITUDE_CONTROL
            | mavlink.MAV_SYS_STATUS_SENSOR_XY_POSITION_CONTROL
            | mavlink.MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS)
_NOT_FAILING = (mavlink.MAV_SYS_STATUS_GEOFENCE | mavlink.MAV_SYS_STATUS_TERRAIN
                | mavlink.MAV_SYS_STATUS_LOGGING)


@dataclass(frozen=True, slots=True)
class TelemetrySample:
    """What the telemetry reports of one instant, SI (the SIL loop fills it at 10 Hz).

    ``target_bearing_rad`` and ``waypoint_distance_m`` are to where the aircraft is going:
    the active waypoint in the mission, the circle's centre in the other modes;
    ``cross_track_m`` is the guidance's (the radial error on a circle);
    ``active_waypoint`` is the mission's waypoint index (-1 for none);
    ``battery_energy_j`` the battery's full energy (``battery_remaining_pct`` is of it).
    """

    time_s: float
    lat_deg: float
    lon_deg: float
    altitude_amsl_m: float
    altitude_relative_m: float
    v_north_mps: float
    v_east_mps: float
    v_down_mps: float
    phi_rad: float
    theta_rad: float
    psi_rad: float
    p_radps: float
    q_radps: float
    r_radps: float
    airspeed_mps: float
    throttle: float
    battery_voltage_v: float
    battery_current_a: float
    battery_remaining_pct: float
    battery_consumed_j: float
    phi_ref_rad: float
    psi_ref_rad: float
    target_bearing_rad: float
    waypoint_distance_m: float
    altitude_error_m: float
    airspeed_error_mps: float
    cross_track_m: float
    active_waypoint: int
    battery_energy_j: float


class Pacer:
    """Keeps the wall clock ``speedup`` times faster than simulated time (1 = real time).

    It only ever sleeps to hold the pace: a slow or absent ground station cannot slow the
    flight, since every send is non-blocking.
    """

    def __init__(self, speedup: float) -> None:
        if not speedup > 0.0:
            raise ValueError("speedup must be positive")
        self.speedup = speedup
        self._wall0: float | None = None

    def wait(self, sim_time_s: float) -> None:
        """Sleep until the wall clock reaches simulated time ``sim_time_s``."""
        now = time.monotonic()
        if self._wall0 is None:
            self._wall0 = now - sim_time_s / self.speedup
            return
        delay = self._wall0 + sim_time_s / self.speedup - now
        if delay > 0.0:
            time.sleep(delay)


class TelemetryStreams:
    """The messages the vehicle sends of itself, each when it is due (module docstring).

    Parameters
    ----------
    vehicle : campaigns.telemetry.VehicleLink
        Whose state is reported: its ``flying``, ``mode``, ``mission`` and ``first_seq``.
    transport : campaigns.telemetry.transport.Transport
        Where the messages go.

    Attributes
    ----------
    current_seq : int
        The mission's waypoint index last reported as the target (-1 for none yet).
    """

    def __init__(self, vehicle, transport) -> None:
        self.vehicle = vehicle
        self.transport = transport
        self.current_seq = -1
        self._next_slow_s = self._next_fast_s = self._next_home_s = 0.0
        self._last_sample: TelemetrySample | None = None
        self._boot_offset_s = 0.0
        self._last_boot_s = 0.0
        self._idle_since = time.monotonic()
        self._next_idle_beat = 0.0
        self._mission_done = False

    # --- the vehicle's clock ------------------------------------------------------------
    def boot_time_s(self) -> float:
        """The vehicle's clock: simulated time in flight, wall time while waiting, s."""
        if self.vehicle.flying and self._last_sample is not None:
            return self._boot_offset_s + self._last_sample.time_s
        return self._last_boot_s + (time.monotonic() - self._idle_since)

    def _boot_ms(self) -> int:
        return int(round(self.boot_time_s() * 1000.0))

    def start_flight(self) -> None:
        """A flight starts (called before the vehicle says it flies): the clock goes on
        from where it is, in simulated time; every stream is due at once."""
        self._boot_offset_s = self.boot_time_s()
        self._last_sample = None
        self._next_slow_s = self._next_fast_s = self._next_home_s = 0.0
        self.current_seq = -1
        self._mission_done = False

    def end_flight(self) -> None:
        """The flight ends (called before the vehicle says it no longer flies): the clock
        goes on from where it is, in wall time."""
        self._last_boot_s = self.boot_time_s()
        self._idle_since = time.monotonic()

    # --- what is due ----------------------------------------------------------------------
    def idle(self) -> None:
        """While no flight runs: heartbeat and status at 1 Hz of wall time."""
        now = time.monotonic()
        if now >= self._next_idle_beat:
            self._next_idle_beat = now + 1.0
            self.heartbeat()
            self._send_sys_status(None)

    def publish(self, sample: TelemetrySample) -> None:
        """Send what is due at ``sample.time_s``."""
        t = sample.time_s
        self._last_sample = sample
        if t + 1e-9 >= self._next_slow_s:
            self._next_slow_s = t + 1.0
            self.heartbeat()
            self._send_sys_status(sample)
            self._send_battery(sample)
            self._send_gps(sample)
            self.transport.send(self.transport.mav.system_time_send, int(time.time() * 1e6),
                                self._boot_ms())
            if sample.active_waypoint >= 0:
                self.send_mission_current(sample.active_waypoint)
        if t + 1e-9 >= self._next_home_s:
            self._next_home_s = t + _HOME_EVERY_S
            self.send_home()
        if t + 1e-9 >= self._next_fast_s:
            self._next_fast_s = t + 0.1
            self._send_fast(sample)
        if sample.active_waypoint != self.current_seq and sample.active_waypoint >= 0:
            self.current_seq = sample.active_waypoint
            self.send_mission_current(sample.active_waypoint)

    def item_reached(self, waypoint: int, last: bool) -> None:
        """Waypoint ``waypoint`` (guidance index) was reached; ``last`` ends the mission."""
        first_seq = self.vehicle.first_seq
        self.transport.send(self.transport.mav.mission_item_reached_send, waypoint + first_seq)
        if last:
            self._mission_done = True
            self.transport.statustext(mavlink.MAV_SEVERITY_INFO,
                                      f"mission complete: item {waypoint + first_seq} reached")

    # --- the messages ---------------------------------------------------------------------
    def heartbeat(self) -> None:
        """Send a heartbeat (and the standard-modes CURRENT_MODE)."""
        send, mav = self.transport.send, self.transport.mav
        mode, flying = self.vehicle.mode, self.vehicle.flying
        state = mavlink.MAV_STATE_ACTIVE if flying else mavlink.MAV_STATE_STANDBY
        send(mav.heartbeat_send, mavlink.MAV_TYPE_FIXED_WING, mavlink.MAV_AUTOPILOT_GENERIC,
             base_mode(mode, flying), CUSTOM_MODES[mode], state)
        send(mav.current_mode_send, STANDARD_MODES[mode], CUSTOM_MODES[mode],
             CUSTOM_MODES[mode])

    def send_mission_current(self, waypoint: int) -> None:
        """MISSION_CURRENT: the item of ``waypoint``, the item count, the mission's state."""
        vehicle = self.vehicle
        mission = vehicle.mission
        total = missions.item_count(mission, vehicle.home_item) if mission is not None else 0
        if mission is None:
            state = mavlink.MISSION_STATE_NO_MISSION
        elif not vehicle.flying:
            state = mavlink.MISSION_STATE_NOT_STARTED
        elif self._mission_done:
            state = mavlink.MISSION_STATE_COMPLETE
        elif vehicle.mode is FlightMode.AUTO:
            state = mavlink.MISSION_STATE_ACTIVE
        else:
            state = mavlink.MISSION_STATE_PAUSED
        in_mission = 1 if vehicle.mode is FlightMode.AUTO else 2
        self.transport.send(self.transport.mav.mission_current_send,
                            int(waypoint) + vehicle.first_seq, total, state, in_mission)

    def send_home(self) -> None:
        """HOME_POSITION of the mission (nothing without one)."""
        mission = self.vehicle.mission
        if mission is None:
            return
        self.transport.send(self.transport.mav.home_position_send,
                            int(round(mission.home_lat_deg * 1e7)),
                            int(round(mission.home_lon_deg * 1e7)),
                            int(round(mission.home_altitude_m * 1000.0)), 0.0, 0.0, 0.0,
                            [1.0, 0.0, 0.0, 0.0], 0.0, 0.0, 0.0, int(time.time() * 1e6))

    def send_version(self) -> None:
        """AUTOPILOT_VERSION: MAVLink 2, mission items as integers, float parameters."""
        capabilities = (mavlink.MAV_PROTOCOL_CAPABILITY_MISSION_INT
                        | mavlink.MAV_PROTOCOL_CAPABILITY_PARAM_FLOAT
                        | mavlink.MAV_PROTOCOL_CAPABILITY_COMMAND_INT
                        | mavlink.MAV_PROTOCOL_CAPABILITY_MAVLINK2)
        self.transport.send(self.transport.mav.autopilot_version_send, capabilities,
                            0x00010000, 0, 0, 0, [0] * 8, [0] * 8, [0] * 8, 0, 0, 850)

    def send_available_mode(self, index: int) -> None:
        """AVAILABLE_MODES for mode ``index`` (1-based, the order of CUSTOM_MODES)."""
        modes = list(CUSTOM_MODES)
        mode = modes[index - 1]
        self.transport.send(self.transport.mav.available_modes_send, len(modes), index,
                            STANDARD_MODES[mode], CUSTOM_MODES[mode], 0,
                            MODE_NAMES[mode].encode("ascii"))

    def _send_sys_status(self, s: TelemetrySample | None) -> None:
        send, mav = self.transport.send, self.transport.mav
        present = _SENSORS | _CONTROL
        enabled = _SENSORS | (_CONTROL if self.vehicle.flying else 0)
        health = present | _NOT_FAILING
        if s is None:
            send(mav.sys_status_send, present, enabled, health, 0, 0, -1, -1,
                 0, 0, 0, 0, 0, 0)
            return
        remaining = int(max(0, min(100, round(s.battery_remaining_pct))))
        send(mav.sys_status_send, present, enabled, health, 0,
             int(round(s.battery_voltage_v * 1000.0)),
             int(round(s.battery_current_a * 100.0)), remaining, 0, 0, 0, 0, 0, 0)

    def _send_battery(self, s: TelemetrySample) -> None:
        voltage_mv = int(round(s.battery_voltage_v * 1000.0))
        remaining = int(max(0, min(100, round(s.battery_remaining_pct))))
        power_w = s.battery_voltage_v * s.battery_current_a
        left_j = s.battery_remaining_pct / 100.0 * s.battery_energy_j
        # time left at the present power draw; 0 is "not known" in the message
        time_left_s = int(min(left_j / power_w, 2**31 - 1)) if power_w > 1e-3 else 0
        # the failsafes' stage (BATT_LOW_PCT, BATT_CRT_PCT)
        state = _CHARGE_STATES[battery_stage(s.battery_remaining_pct,
                                             self.vehicle.parameters.values)]
        cells = [min(max(voltage_mv, 0), 65534)] + [65535] * 9
        consumed_mah = (int(round(s.battery_consumed_j / s.battery_voltage_v / 3.6))
                        if s.battery_voltage_v > 0 else -1)  # mAh from J at the present voltage
        self.transport.send(self.transport.mav.battery_status_send, 0,
                            mavlink.MAV_BATTERY_FUNCTION_ALL, mavlink.MAV_BATTERY_TYPE_LIPO,
                            32767, cells, int(round(s.battery_current_a * 100.0)),
                            consumed_mah, int(round(s.battery_consumed_j / 100.0)),  # hJ
                            remaining, time_left_s, state)

    def _send_gps(self, s: TelemetrySample) -> None:
        ground_speed = math.hypot(s.v_north_mps, s.v_east_mps)
        course_cdeg = (int(round(math.degrees(math.atan2(s.v_east_mps, s.v_north_mps))
                                 % 360.0 * 100.0)) % 36000 if ground_speed > 0.1 else 65535)
        self.transport.send(self.transport.mav.gps_raw_int_send, int(round(s.time_s * 1e6)),
                            mavlink.GPS_FIX_TYPE_3D_FIX, int(round(s.lat_deg * 1e7)),
                            int(round(s.lon_deg * 1e7)),
                            int(round(s.altitude_amsl_m * 1000.0)), 100, 150,
                            int(round(ground_speed * 100.0)), course_cdeg, 12)

    def _send_fast(self, s: TelemetrySample) -> None:
        send, mav = self.transport.send, self.transport.mav
        boot_ms = self._boot_ms()
        heading = math.degrees(s.psi_rad) % 360.0
        ground_speed = math.hypot(s.v_north_mps, s.v_east_mps)
        send(mav.attitude_send, boot_ms, s.phi_rad, s.theta_rad, s.psi_rad,
             s.p_radps, s.q_radps, s.r_radps)
        send(mav.global_position_int_send, boot_ms,
             int(round(s.lat_deg * 1e7)), int(round(s.lon_deg * 1e7)),
             int(round(s.altitude_amsl_m * 1000.0)),
             int(round(s.altitude_relative_m * 1000.0)),
             int(round(s.v_north_mps * 100.0)), int(round(s.v_east_mps * 100.0)),
             int(round(s.v_down_mps * 100.0)), int(round(heading * 100.0)) % 36000)
        send(mav.vfr_hud_send, s.airspeed_mps, ground_speed, int(round(heading)) % 360,
             int(round(100.0 * min(max(s.throttle, 0.0), 1.0))), s.altitude_amsl_m,
             -s.v_down_mps)
        send(mav.nav_controller_output_send, math.degrees(s.phi_ref_rad),
             0.0, int(round(math.degrees(s.psi_ref_rad))) % 360,
             int(round(math.degrees(s.target_bearing_rad))) % 360,
             int(min(round(s.waypoint_distance_m), 65535)),
             s.altitude_error_m, s.airspeed_error_mps, s.cross_track_m)
