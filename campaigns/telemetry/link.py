"""The simulated vehicle's end of a MAVLink 2 connection: streams and protocol answers.

The vehicle is a fixed wing reporting ``MAV_AUTOPILOT_GENERIC``, system 1 (or the run's
number in a campaign), component 1. Streams, by simulated time while it flies:

* 1 Hz: ``HEARTBEAT`` (ArduPlane custom modes, :mod:`campaigns.telemetry.modes`),
  ``CURRENT_MODE``, ``SYS_STATUS`` (sensor bits below), ``BATTERY_STATUS`` (voltage,
  current, consumed charge and energy, remaining % and time), ``GPS_RAW_INT`` (3D fix),
  ``SYSTEM_TIME``, ``MISSION_CURRENT``; every 5 s ``HOME_POSITION``;
* 10 Hz: ``ATTITUDE``, ``GLOBAL_POSITION_INT``, ``VFR_HUD``, ``NAV_CONTROLLER_OUTPUT``
  (the guidance's own cross-track error, distance and bearing to where it is going);
* on change: ``MISSION_CURRENT`` when the target waypoint changes, ``MISSION_ITEM_REACHED``
  when a waypoint is reached, ``STATUSTEXT`` for what a pilot should read (mission
  accepted or refused and why, mode changes, flight ended or failed, a refused parameter).

While it waits for a mission (no flight): heartbeat and ``SYS_STATUS`` at 1 Hz of wall
time, state ``STANDBY``, disarmed.

``SYS_STATUS``: present and enabled are the simulated sensors and control loops (gyro,
accelerometer, magnetometer, barometer, airspeed, GPS, AHRS, rate, attitude, heading,
altitude and position control, motor, battery); healthy are those, and the checks that
are not failing although nothing is there to fail them (geofence, terrain, logging), as
ground stations read a cleared health bit as a failure: MAVProxy's fence module says
"fence breach" when the geofence bit is not healthy.

Answers at any time: the mission protocol (:mod:`campaigns.telemetry.missions`, download
and upload, item 0 home), the parameter protocol (:mod:`campaigns.telemetry.parameters`),
commands and mode changes (:mod:`campaigns.telemetry.commands`), ``MISSION_SET_CURRENT``,
``MISSION_ITEM_INT`` with ``current = 2`` (fly there), MAVLink FTP with a NAK (no files:
a ground station falls back to the parameter protocol at once).

Units are those of the MAVLink common definitions: degE7, mm, cm/s, cdeg, mV, cA, %.
A link with no ground station, a ground station that leaves and comes back, and garbage on
the link never touch the simulation: every send is non-blocking and a failed one is
counted and dropped, unparsable bytes are dropped by pymavlink's parser, a message that
does not make sense is ignored or refused with its reason, and nothing received can raise
into the flight.
"""

from __future__ import annotations

import math
import socket
import struct
import time

from campaigns.sil.flight_modes import (
    DEFAULT_LOITER_RADIUS_M,
    FlightMode,
    check_loiter_radius,
    settings_with,
)
from campaigns.telemetry import commands, missions
from campaigns.telemetry.mavlink import mavlink, mavutil
from campaigns.telemetry.modes import CUSTOM_MODES, MODE_NAMES, STANDARD_MODES, base_mode
from campaigns.telemetry.parameters import ParameterTable
from campaigns.telemetry.streams import TelemetrySample
from guidance.settings import GuidanceSettings

__all__ = ["COMPONENT_ID", "LISTENING_SCHEMES", "SYSTEM_ID", "VehicleLink", "url_for_run"]

SYSTEM_ID = 1
COMPONENT_ID = 1
_UPLOAD_RETRY_S = 1.0
_UPLOAD_MAX_RETRIES = 5
_HOME_EVERY_S = 5.0
_STATUSTEXT_CHUNK = 50
#: The same refusal is said once in this long, s.
_REFUSAL_REPEAT_S = 5.0
#: A MAVLink FTP NAK, error "unknown command" (the FTP payload's opcode 129, error 7).
_FTP_NAK, _FTP_UNKNOWN_COMMAND = 129, 7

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


def _text(raw) -> str:
    if isinstance(raw, bytes):
        raw = raw.decode("ascii", "replace")
    return str(raw).rstrip("\x00")


class VehicleLink:
    """The simulated vehicle's end of a MAVLink connection (module docstring).

    Parameters
    ----------
    url : str
        Any pymavlink connection string: ``udpout:127.0.0.1:14550`` (send to a ground
        station listening there), ``udpin:0.0.0.0:14550`` (wait for one), ``tcp:host:port``.
    mission : Mission or None
        The mission served to downloads; None while waiting for an upload.
    parameters : ParameterTable, optional
        Parameters served by the parameter protocol; the defaults of ``base_settings``.
    system_id : int, optional
        MAVLink system id (1; a campaign's run ``i`` is ``i + 1``).
    base_settings : GuidanceSettings, optional
        The guidance settings the parameters change (the defaults).
    home_item : bool, optional
        Missions carry home as item 0 (ArduPilot's convention, the default); False: they do
        not (MAVLink's default, QGroundControl's for a generic vehicle).

    Attributes
    ----------
    navigator : campaigns.sil.flight_modes.Navigator or None
        The flight's guidance while a commandable flight is flown.
    flying : bool
        A flight is in progress.
    accept_uploads : bool
        Mission uploads are accepted (while waiting for a mission).
    read_only_reason : str
        When set, commands and parameter changes are refused with this reason (a
        campaign's flights are fixed by its settings).
    check_start : callable or None
        Called with an uploaded mission before it is accepted; raises ValueError if the
        flight cannot start with it.
    uploaded : Mission or None
        The last mission accepted from a ground station.
    """

    def __init__(self, url: str, mission=None, parameters: ParameterTable | None = None, *,
                 system_id: int = SYSTEM_ID, base_settings: GuidanceSettings | None = None,
                 home_item: bool = True) -> None:
        if not 1 <= system_id <= 250:
            raise ValueError(f"system id {system_id} outside 1..250")
        self.url = url
        self.system_id = system_id
        self.home_item = bool(home_item)
        #: the item number of the mission's first waypoint (1 after home, or 0)
        self.first_seq = int(self.home_item)
        self.connection = _open(url, system_id)
        self.mav = self.connection.mav
        self.mission = mission
        self.base_settings = base_settings or GuidanceSettings()
        self.parameters = parameters or ParameterTable.from_settings(
            self.base_settings, DEFAULT_LOITER_RADIUS_M)
        self.navigator = None
        self.flying = False
        self.accept_uploads = mission is None
        self.read_only_reason = ""
        self.check_start = None
        self.uploaded = None
        self.upload_error = ""
        self.send_errors = 0
        self.received = 0
        self.refused = 0
        self._upload: dict | None = None
        self._next_slow_s = self._next_fast_s = self._next_home_s = 0.0
        self._current_seq = -1
        self._peers: set[tuple[int, int]] = set()
        self._last_sample: TelemetrySample | None = None
        self._boot_offset_s = 0.0
        self._last_boot_s = 0.0
        self._idle_since = time.monotonic()
        self._next_idle_beat = 0.0
        self._text_id = 0
        self._mission_done = False
        self._last_refusal = ("", 0.0)

    # --- state ---------------------------------------------------------------------------
    @property
    def mode(self) -> FlightMode:
        """The flight mode reported (AUTO unless a commandable flight is elsewhere)."""
        return self.navigator.mode if self.navigator is not None else FlightMode.AUTO

    def flight_settings(self, overrides: dict[str, float] | None = None) -> GuidanceSettings:
        """The guidance settings the parameters give (ValueError if they do not fit)."""
        return settings_with(self.base_settings, **self.parameters.settings_changes(overrides))

    def boot_time_s(self) -> float:
        """The vehicle's clock: simulated time in flight, wall time while waiting, s."""
        if self.flying and self._last_sample is not None:
            return self._boot_offset_s + self._last_sample.time_s
        return self._last_boot_s + (time.monotonic() - self._idle_since)

    def start_flight(self, mission, navigator=None) -> None:
        """A flight of ``mission`` starts (commanded through ``navigator`` if given)."""
        self._boot_offset_s = self.boot_time_s()
        self.mission, self.navigator, self.flying = mission, navigator, True
        self.accept_uploads = False
        self._last_sample = None
        self._next_slow_s = self._next_fast_s = self._next_home_s = 0.0
        self._current_seq = -1
        self._mission_done = False
        self.statustext(mavlink.MAV_SEVERITY_INFO,
                        f"flying {len(mission.waypoints)} waypoints, "
                        f"{mission.path_length_m:.0f} m, in AUTO")

    def end_flight(self, text: str, severity: int = mavlink.MAV_SEVERITY_INFO, *,
                   accept_uploads: bool = True) -> None:
        """The flight is over: say why, then wait (uploads accepted if ``accept_uploads``)."""
        self._last_boot_s = self.boot_time_s()
        self._idle_since = time.monotonic()
        self.flying, self.navigator = False, None
        self.accept_uploads = accept_uploads
        self.statustext(severity, text)
        self.heartbeat()

    # --- sending ------------------------------------------------------------------------
    def _send(self, fn, *args) -> None:
        try:
            fn(*args)
        except (OSError, struct.error, ValueError):
            # nobody listening, a ground station gone, a value out of its field: the
            # flight goes on
            self.send_errors += 1

    def statustext(self, severity: int, text: str) -> None:
        """Send ``text`` as STATUSTEXT, in 50-character chunks when longer."""
        data = text.encode("ascii", "replace")
        if len(data) <= _STATUSTEXT_CHUNK:
            self._send(self.mav.statustext_send, severity, data, 0, 0)
            return
        self._text_id = self._text_id % 65535 + 1
        chunks = [data[i:i + _STATUSTEXT_CHUNK] for i in range(0, len(data), _STATUSTEXT_CHUNK)]
        if len(chunks[-1]) == _STATUSTEXT_CHUNK:
            chunks.append(b"")  # a full last chunk is followed by an empty one
        for seq, chunk in enumerate(chunks):
            self._send(self.mav.statustext_send, severity, chunk, self._text_id, seq)

    def refuse(self, text: str) -> None:
        """Tell the pilot why something was refused (once: ground stations retry a refused
        request, MAVProxy three times a second or more apart, and the same reason within
        :data:`_REFUSAL_REPEAT_S` is not sent again)."""
        self.refused += 1
        now = time.monotonic()
        if text == self._last_refusal[0] and now - self._last_refusal[1] < _REFUSAL_REPEAT_S:
            return
        self._last_refusal = (text, now)
        self.statustext(mavlink.MAV_SEVERITY_WARNING, text)

    def heartbeat(self) -> None:
        """Send a heartbeat (and the standard-modes CURRENT_MODE)."""
        mode = self.mode
        state = mavlink.MAV_STATE_ACTIVE if self.flying else mavlink.MAV_STATE_STANDBY
        self._send(self.mav.heartbeat_send, mavlink.MAV_TYPE_FIXED_WING,
                   mavlink.MAV_AUTOPILOT_GENERIC, base_mode(mode, self.flying),
                   CUSTOM_MODES[mode], state)
        self._send(self.mav.current_mode_send, STANDARD_MODES[mode], CUSTOM_MODES[mode],
                   CUSTOM_MODES[mode])

    def idle(self) -> None:
        """While no flight runs: heartbeat and status at 1 Hz of wall time, then answer."""
        now = time.monotonic()
        if now >= self._next_idle_beat:
            self._next_idle_beat = now + 1.0
            self.heartbeat()
            self._send_sys_status(None)
        self.poll()

    def publish(self, sample: TelemetrySample) -> None:
        """Send what is due at ``sample.time_s``, then answer what came in."""
        t = sample.time_s
        self._last_sample = sample
        if t + 1e-9 >= self._next_slow_s:
            self._next_slow_s = t + 1.0
            self.heartbeat()
            self._send_sys_status(sample)
            self._send_battery(sample)
            self._send_gps(sample)
            self._send(self.mav.system_time_send, int(time.time() * 1e6),
                       self._boot_ms())
            if sample.active_waypoint >= 0:
                self.send_mission_current(sample.active_waypoint)
        if t + 1e-9 >= self._next_home_s:
            self._next_home_s = t + _HOME_EVERY_S
            self.send_home()
        if t + 1e-9 >= self._next_fast_s:
            self._next_fast_s = t + 0.1
            self._send_fast(sample)
        if sample.active_waypoint != self._current_seq and sample.active_waypoint >= 0:
            self._current_seq = sample.active_waypoint
            self.send_mission_current(sample.active_waypoint)
        self.poll()

    def item_reached(self, waypoint: int, last: bool) -> None:
        """Waypoint ``waypoint`` (guidance index) was reached; ``last`` ends the mission."""
        self._send(self.mav.mission_item_reached_send, waypoint + self.first_seq)
        if last:
            self._mission_done = True
            self.statustext(mavlink.MAV_SEVERITY_INFO,
                            f"mission complete: item {waypoint + self.first_seq} reached")

    def _boot_ms(self) -> int:
        return int(round(self.boot_time_s() * 1000.0))

    def send_mission_current(self, waypoint: int) -> None:
        """MISSION_CURRENT: the item of ``waypoint``, the item count, the mission's state."""
        total = (missions.item_count(self.mission, self.home_item)
                 if self.mission is not None else 0)
        if self.mission is None:
            state = mavlink.MISSION_STATE_NO_MISSION
        elif not self.flying:
            state = mavlink.MISSION_STATE_NOT_STARTED
        elif self._mission_done:
            state = mavlink.MISSION_STATE_COMPLETE
        elif self.mode is FlightMode.AUTO:
            state = mavlink.MISSION_STATE_ACTIVE
        else:
            state = mavlink.MISSION_STATE_PAUSED
        in_mission = 1 if self.mode is FlightMode.AUTO else 2
        self._send(self.mav.mission_current_send, int(waypoint) + self.first_seq, total, state,
                   in_mission)

    def send_home(self) -> None:
        """HOME_POSITION of the mission (nothing without one)."""
        mission = self.mission
        if mission is None:
            return
        self._send(self.mav.home_position_send, int(round(mission.home_lat_deg * 1e7)),
                   int(round(mission.home_lon_deg * 1e7)),
                   int(round(mission.home_altitude_m * 1000.0)), 0.0, 0.0, 0.0,
                   [1.0, 0.0, 0.0, 0.0], 0.0, 0.0, 0.0, int(time.time() * 1e6))

    def _send_sys_status(self, s: TelemetrySample | None) -> None:
        present = _SENSORS | _CONTROL
        enabled = _SENSORS | (_CONTROL if self.flying else 0)
        health = present | _NOT_FAILING
        if s is None:
            self._send(self.mav.sys_status_send, present, enabled, health, 0, 0, -1, -1,
                       0, 0, 0, 0, 0, 0)
            return
        remaining = int(max(0, min(100, round(s.battery_remaining_pct))))
        self._send(self.mav.sys_status_send, present, enabled, health, 0,
                   int(round(s.battery_voltage_v * 1000.0)),
                   int(round(s.battery_current_a * 100.0)), remaining, 0, 0, 0, 0, 0, 0)

    def _send_battery(self, s: TelemetrySample) -> None:
        voltage_mv = int(round(s.battery_voltage_v * 1000.0))
        remaining = int(max(0, min(100, round(s.battery_remaining_pct))))
        power_w = s.battery_voltage_v * s.battery_current_a
        left_j = s.battery_remaining_pct / 100.0 * s.battery_energy_j
        # time left at the present power draw; 0 is "not known" in the message
        time_left_s = int(min(left_j / power_w, 2**31 - 1)) if power_w > 1e-3 else 0
        state = (mavlink.MAV_BATTERY_CHARGE_STATE_CRITICAL if remaining < 10
                 else mavlink.MAV_BATTERY_CHARGE_STATE_LOW if remaining < 20
                 else mavlink.MAV_BATTERY_CHARGE_STATE_OK)
        cells = [min(max(voltage_mv, 0), 65534)] + [65535] * 9
        consumed_mah = (int(round(s.battery_consumed_j / s.battery_voltage_v / 3.6))
                        if s.battery_voltage_v > 0 else -1)  # mAh from J at the present voltage
        self._send(self.mav.battery_status_send, 0, mavlink.MAV_BATTERY_FUNCTION_ALL,
                   mavlink.MAV_BATTERY_TYPE_LIPO, 32767, cells,
                   int(round(s.battery_current_a * 100.0)), consumed_mah,
                   int(round(s.battery_consumed_j / 100.0)),  # hJ
                   remaining, time_left_s, state)

    def _send_gps(self, s: TelemetrySample) -> None:
        ground_speed = math.hypot(s.v_north_mps, s.v_east_mps)
        course_cdeg = (int(round(math.degrees(math.atan2(s.v_east_mps, s.v_north_mps))
                                 % 360.0 * 100.0)) % 36000 if ground_speed > 0.1 else 65535)
        self._send(self.mav.gps_raw_int_send, int(round(s.time_s * 1e6)),
                   mavlink.GPS_FIX_TYPE_3D_FIX, int(round(s.lat_deg * 1e7)),
                   int(round(s.lon_deg * 1e7)), int(round(s.altitude_amsl_m * 1000.0)),
                   100, 150, int(round(ground_speed * 100.0)), course_cdeg, 12)

    def _send_fast(self, s: TelemetrySample) -> None:
        boot_ms = self._boot_ms()
        heading = math.degrees(s.psi_rad) % 360.0
        ground_speed = math.hypot(s.v_north_mps, s.v_east_mps)
        self._send(self.mav.attitude_send, boot_ms, s.phi_rad, s.theta_rad, s.psi_rad,
                   s.p_radps, s.q_radps, s.r_radps)
        self._send(self.mav.global_position_int_send, boot_ms,
                   int(round(s.lat_deg * 1e7)), int(round(s.lon_deg * 1e7)),
                   int(round(s.altitude_amsl_m * 1000.0)),
                   int(round(s.altitude_relative_m * 1000.0)),
                   int(round(s.v_north_mps * 100.0)), int(round(s.v_east_mps * 100.0)),
                   int(round(s.v_down_mps * 100.0)), int(round(heading * 100.0)) % 36000)
        self._send(self.mav.vfr_hud_send, s.airspeed_mps, ground_speed, int(round(heading)) % 360,
                   int(round(100.0 * min(max(s.throttle, 0.0), 1.0))), s.altitude_amsl_m,
                   -s.v_down_mps)
        self._send(self.mav.nav_controller_output_send, math.degrees(s.phi_ref_rad),
                   0.0, int(round(math.degrees(s.psi_ref_rad))) % 360,
                   int(round(math.degrees(s.target_bearing_rad))) % 360,
                   int(min(round(s.waypoint_distance_m), 65535)),
                   s.altitude_error_m, s.airspeed_error_mps, s.cross_track_m)

    # --- receiving ----------------------------------------------------------------------
    def poll(self, max_messages: int = 50) -> None:
        """Answer the messages waiting on the link (never blocks, never raises)."""
        redial = getattr(self.connection, "redial", None)
        if redial is not None:
            redial.tick()
            if redial.lost_since is not None:
                return
        for _ in range(max_messages):
            try:
                message = self.connection.recv_match(blocking=False)
            except Exception:  # noqa: BLE001 - a broken datagram or a reset connection
                return
            if message is None:
                break
            self.received += 1
            try:
                self._handle(message)
            except Exception:  # noqa: BLE001 - a malformed message changes nothing
                self.refused += 1
                continue
        self._upload_timeouts()

    def _for_us(self, message) -> bool:
        target = getattr(message, "target_system", self.system_id)
        return target in (0, self.system_id)

    def _handle(self, message) -> None:
        kind = message.get_type()
        if kind == "BAD_DATA" or not self._for_us(message):
            return
        component = getattr(message, "target_component", COMPONENT_ID)
        if component not in (0, COMPONENT_ID):
            return
        peer = self._peer(message)
        if peer not in self._peers:
            # a ground station that just connected waits for a heartbeat before it reads
            # anything else (MAVProxy drops what comes first): greet it before answering
            self._peers.add(peer)
            self.heartbeat()
        handler = _HANDLERS.get(kind)
        if handler is not None:
            handler(self, message)

    def _peer(self, message) -> tuple[int, int]:
        return message.get_srcSystem(), message.get_srcComponent()

    # mission download
    def _on_request_list(self, message) -> None:
        mission_type = getattr(message, "mission_type", mavlink.MAV_MISSION_TYPE_MISSION)
        count = 0
        if mission_type == mavlink.MAV_MISSION_TYPE_MISSION and self.mission is not None:
            count = missions.item_count(self.mission, self.home_item)
        self._send(self.mav.mission_count_send, *self._peer(message), count, mission_type)

    def _on_request_item(self, message) -> None:
        mission_type = getattr(message, "mission_type", mavlink.MAV_MISSION_TYPE_MISSION)
        try:
            if mission_type != mavlink.MAV_MISSION_TYPE_MISSION or self.mission is None:
                raise IndexError(message.seq)
            frame, command, lat, lon, alt = missions.download_item(self.mission, message.seq,
                                                                   self.home_item)
        except IndexError:
            self._send(self.mav.mission_ack_send, *self._peer(message),
                       mavlink.MAV_MISSION_INVALID_SEQUENCE, mission_type)
            return
        current = int(message.seq == max(self._current_seq, 0) + self.first_seq)
        if message.get_type() == "MISSION_REQUEST":  # the older float message
            if frame == mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT:
                frame = mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT
            self._send(self.mav.mission_item_send, *self._peer(message), message.seq, frame,
                       command, current, 1, 0.0, 0.0, 0.0, math.nan, lat, lon, alt,
                       mavlink.MAV_MISSION_TYPE_MISSION)
            return
        self._send(self.mav.mission_item_int_send, *self._peer(message), message.seq, frame,
                   command, current, 1, 0.0, 0.0, 0.0, math.nan, int(round(lat * 1e7)),
                   int(round(lon * 1e7)), alt, mavlink.MAV_MISSION_TYPE_MISSION)

    def _on_mission_ack(self, message) -> None:
        pass  # the end of a download; nothing to do

    # mission upload
    def _ack_mission(self, peer, result: int, mission_type: int) -> None:
        self._send(self.mav.mission_ack_send, *peer, result, mission_type)

    def _reject_upload(self, peer, error: missions.MissionRejected) -> None:
        self.upload_error = str(error)
        self._ack_mission(peer, error.result, mavlink.MAV_MISSION_TYPE_MISSION)
        self.refuse(f"mission refused: {error}")

    def _on_mission_count(self, message) -> None:
        peer = self._peer(message)
        mission_type = getattr(message, "mission_type", mavlink.MAV_MISSION_TYPE_MISSION)
        if mission_type != mavlink.MAV_MISSION_TYPE_MISSION:
            # no fence or rally points: an empty list is what the vehicle has already
            self._ack_mission(peer, mavlink.MAV_MISSION_ACCEPTED if message.count == 0
                              else mavlink.MAV_MISSION_UNSUPPORTED, mission_type)
            return
        if not self.accept_uploads:
            reason = self.read_only_reason or "a mission is being flown"
            self._reject_upload(peer, missions.MissionRejected(
                mavlink.MAV_MISSION_DENIED, None, reason))
            return
        try:
            missions.check_count(message.count, self.home_item)
        except missions.MissionRejected as error:
            self._reject_upload(peer, error)
            return
        self._upload = {"peer": peer, "count": message.count, "items": {}, "asked_s": 0.0,
                        "retries": 0}
        self._ask_next()

    def _ask_next(self) -> None:
        upload = self._upload
        seq = len(upload["items"])
        upload["asked_s"] = time.monotonic()
        self._send(self.mav.mission_request_int_send, *upload["peer"], seq,
                   mavlink.MAV_MISSION_TYPE_MISSION)

    def _on_mission_item(self, message) -> None:
        if getattr(message, "mission_type", 0) != mavlink.MAV_MISSION_TYPE_MISSION:
            return
        upload = self._upload
        in_upload = upload is not None and self._peer(message) == upload["peer"]
        if message.get_type() == "MISSION_ITEM":  # float degrees, the older message
            x, y = message.x * 1e7, message.y * 1e7
        else:
            x, y = message.x, message.y
        if not in_upload and message.current == 2:  # ArduPilot's "fly to this point"
            result = commands.guided_item(self, message.frame, x, y, message.z)
            self._ack_mission(self._peer(message), result, mavlink.MAV_MISSION_TYPE_MISSION)
            return
        if not in_upload:
            return
        seq = message.seq
        if seq != len(upload["items"]):
            return  # a duplicate or out of order: asked again on the timeout
        upload["items"][seq] = {"command": int(message.command), "frame": int(message.frame),
                                "x": float(x), "y": float(y), "z": float(message.z)}
        upload["retries"] = 0
        if len(upload["items"]) < upload["count"]:
            self._ask_next()
            return
        self._upload = None
        items = [upload["items"][i] for i in range(upload["count"])]
        try:
            settings = self.flight_settings()
            mission = missions.validate_upload(items, settings, self.check_start,
                                               self.home_item)
        except missions.MissionRejected as error:
            self._reject_upload(upload["peer"], error)
            return
        self.uploaded = self.mission = mission
        self.upload_error = ""
        self._ack_mission(upload["peer"], mavlink.MAV_MISSION_ACCEPTED,
                          mavlink.MAV_MISSION_TYPE_MISSION)
        self.statustext(mavlink.MAV_SEVERITY_INFO,
                        f"mission accepted: {len(mission.waypoints)} waypoints, "
                        f"{mission.path_length_m:.0f} m")
        self.send_home()

    def _on_clear_all(self, message) -> None:
        mission_type = getattr(message, "mission_type", mavlink.MAV_MISSION_TYPE_MISSION)
        if mission_type != mavlink.MAV_MISSION_TYPE_MISSION:
            self._ack_mission(self._peer(message), mavlink.MAV_MISSION_ACCEPTED, mission_type)
        elif self.accept_uploads:
            self.mission = self.uploaded = None
            self._ack_mission(self._peer(message), mavlink.MAV_MISSION_ACCEPTED, mission_type)
        else:
            self._ack_mission(self._peer(message), mavlink.MAV_MISSION_DENIED, mission_type)
            self.refuse("mission not cleared: " + (self.read_only_reason
                                                   or "a mission is being flown"))

    def _upload_timeouts(self) -> None:
        upload = self._upload
        if upload is None or time.monotonic() - upload["asked_s"] < _UPLOAD_RETRY_S:
            return
        upload["retries"] += 1
        if upload["retries"] > _UPLOAD_MAX_RETRIES:
            self._upload = None
            self._reject_upload(upload["peer"], missions.MissionRejected(
                mavlink.MAV_MISSION_OPERATION_CANCELLED, len(upload["items"]),
                "the ground station stopped sending items"))
            return
        self._ask_next()

    def _on_set_current(self, message) -> None:
        # the older message has no acknowledgement: MISSION_CURRENT and the text answer it
        self._report(*commands.set_current(self, int(message.seq)))

    def _report(self, result: int, text: str) -> None:
        """Say what a command did (accepted) or why it was refused."""
        if not text:
            return
        if result == mavlink.MAV_RESULT_ACCEPTED:
            self.statustext(mavlink.MAV_SEVERITY_INFO, text)
        else:
            self.refuse(text)

    # parameters
    def send_param(self, name: str) -> None:
        """PARAM_VALUE of ``name`` (value in use, index, count)."""
        table = self.parameters
        self._send(self.mav.param_value_send, name.encode("ascii"), float(table.values[name]),
                   mavlink.MAV_PARAM_TYPE_REAL32, len(table), table.index(name))

    def _on_param_request_list(self, message) -> None:
        for name in self.parameters.names:
            self.send_param(name)

    def _on_param_request_read(self, message) -> None:
        names = self.parameters.names
        name = _text(message.param_id)
        if message.param_index >= 0:
            if message.param_index < len(names):
                self.send_param(names[message.param_index])
        elif name in names:
            self.send_param(name)

    def _on_param_set(self, message) -> None:
        name = _text(message.param_id)
        if name not in self.parameters.values:
            self.refuse(f"no parameter {name[:16]}")
            return
        reason = self.set_parameter(name, float(message.param_value))
        if reason:
            self.refuse(f"{name} not set: {reason}")
        self.send_param(name)  # the value in use, changed or not

    def set_parameter(self, name: str, value: float) -> str:
        """Change parameter ``name`` to ``value`` if it fits (range, the other parameters,
        the flight): applied from the next guidance step. Returns why not, '' when set."""
        table = self.parameters
        if self.read_only_reason:
            return self.read_only_reason
        reason = table.check_range(name, value)
        if reason:
            return reason
        overrides = {name: value}
        try:
            settings = self.flight_settings(overrides)
            radius = table.loiter_radius_m(overrides)
            if self.flying and self.mission is not None:
                missions.check_legs(self.mission, settings.proximity_radius_m,
                                    self.first_seq)
            if self.navigator is not None:
                self.navigator.retune(settings, radius)
            elif self.flying:
                raise ValueError("this flight's guidance is fixed")
            else:
                check_loiter_radius(settings, radius)
        except ValueError as error:
            return table.explain(str(error))
        table.values[name] = float(value)
        return ""

    # commands
    def _ack(self, message, command: int, result: int) -> None:
        self._send(self.mav.command_ack_send, command, result, 0, 0, *self._peer(message))

    def _on_command(self, message) -> None:
        try:
            result, text = commands.execute(self, message)
        except (ValueError, OverflowError, TypeError):  # NaN or inf where a number is read
            result, text = mavlink.MAV_RESULT_DENIED, "command parameters are not valid numbers"
        self._ack(message, message.command, result)
        self._report(result, text)
        commands.after_ack(self, message, result)

    def _on_set_mode(self, message) -> None:
        result, text = commands.set_mode(self, int(message.base_mode), int(message.custom_mode))
        self._ack(message, mavlink.MAVLINK_MSG_ID_SET_MODE, result)
        self._report(result, text)

    def _on_ftp(self, message) -> None:
        payload = bytes(message.payload)
        if len(payload) < 12:
            return
        seq, session, opcode = struct.unpack_from("<HBB", payload)
        reply = bytearray(251)
        struct.pack_into("<HBBBBB", reply, 0, (seq + 1) & 0xFFFF, session, _FTP_NAK, 1,
                         opcode, 0)
        reply[12] = _FTP_UNKNOWN_COMMAND
        self._send(self.mav.file_transfer_protocol_send, 0, *self._peer(message), reply)

    def send_version(self) -> None:
        """AUTOPILOT_VERSION: MAVLink 2, mission items as integers, float parameters."""
        capabilities = (mavlink.MAV_PROTOCOL_CAPABILITY_MISSION_INT
                        | mavlink.MAV_PROTOCOL_CAPABILITY_PARAM_FLOAT
                        | mavlink.MAV_PROTOCOL_CAPABILITY_COMMAND_INT
                        | mavlink.MAV_PROTOCOL_CAPABILITY_MAVLINK2)
        self._send(self.mav.autopilot_version_send, capabilities, 0x00010000, 0, 0, 0,
                   [0] * 8, [0] * 8, [0] * 8, 0, 0, 850)

    def send_available_mode(self, index: int) -> None:
        """AVAILABLE_MODES for mode ``index`` (1-based, the order of CUSTOM_MODES)."""
        modes = list(CUSTOM_MODES)
        mode = modes[index - 1]
        self._send(self.mav.available_modes_send, len(modes), index, STANDARD_MODES[mode],
                   CUSTOM_MODES[mode], 0, MODE_NAMES[mode].encode("ascii"))

    def close(self) -> None:
        """Close the connection."""
        try:
            self.connection.close()
        except (OSError, AttributeError):  # a TCP client whose socket is already gone
            pass


#: pymavlink schemes on which the vehicle listens (a campaign's runs need a port each).
LISTENING_SCHEMES = ("udpin", "udp", "tcpin")


def url_for_run(url: str, index: int) -> str:
    """The URL of a campaign's run ``index``: the same address for a link the run opens
    toward a ground station (``udpout``, ``tcp``, ...), the port plus ``index`` for one it
    listens on (``udpin``, ``tcpin``), since two runs cannot listen on one port.

    Raises
    ------
    ValueError
        A listening URL without a ``:PORT`` at its end, or a port past 65535.
    """
    scheme, _, rest = url.partition(":")
    if scheme not in LISTENING_SCHEMES or index == 0:
        return url
    host, _, port = rest.rpartition(":")
    if not port.isdigit() or not host:
        raise ValueError(f"{url}: expected {scheme}:HOST:PORT")
    if int(port) + index > 65535:
        raise ValueError(f"{url}: port {int(port) + index} of run {index} is past 65535")
    return f"{scheme}:{host}:{int(port) + index}"


def _open(url: str, system_id: int):
    """A pymavlink connection that never blocks the flight. pymavlink's TCP client
    reconnects in its send and receive calls, sleeping a second between attempts; here it
    does not (:class:`_TcpRedial` dials again between the flight's steps instead)."""
    is_tcp_client = url.startswith("tcp:")
    connection = mavutil.mavlink_connection(url, source_system=system_id,
                                            source_component=COMPONENT_ID,
                                            autoreconnect=not is_tcp_client)
    if is_tcp_client:
        _TcpRedial(connection)
    return connection


class _TcpRedial:
    """Keeps a pymavlink TCP client from blocking when its ground station goes away: the
    lost socket is closed (sends are dropped, receives find nothing), and every
    :data:`REDIAL_S` of wall time one connection attempt of at most :data:`DIAL_TIMEOUT_S`
    is made from :meth:`VehicleLink.poll`, so a ground station that comes back is found."""

    REDIAL_S = 5.0
    DIAL_TIMEOUT_S = 0.05

    def __init__(self, connection) -> None:
        self.connection = connection
        self.lost_since: float | None = None
        self._last_attempt = 0.0
        connection.handle_eof = self.lost
        connection.handle_disconnect = self.lost
        connection.redial = self

    def lost(self) -> None:
        """The peer closed or reset the connection."""
        port = self.connection.port
        if port is not None:
            try:
                port.close()
            except OSError:
                pass
        self.connection.port = None
        if self.lost_since is None:
            self.lost_since = time.monotonic()

    def tick(self) -> None:
        """Dial again if the connection is lost and the last attempt is old enough."""
        now = time.monotonic()
        if self.lost_since is None or now - self._last_attempt < self.REDIAL_S:
            return
        self._last_attempt = now
        try:
            port = socket.create_connection(self.connection.destination_addr,
                                            timeout=self.DIAL_TIMEOUT_S)
        except OSError:
            return
        port.setblocking(False)
        port.setsockopt(socket.SOL_TCP, socket.TCP_NODELAY, 1)
        self.connection.port = port
        self.connection.fd = port.fileno()
        self.lost_since = None


_HANDLERS = {
    "MISSION_REQUEST_LIST": VehicleLink._on_request_list,
    "MISSION_REQUEST_INT": VehicleLink._on_request_item,
    "MISSION_REQUEST": VehicleLink._on_request_item,
    "MISSION_ACK": VehicleLink._on_mission_ack,
    "MISSION_COUNT": VehicleLink._on_mission_count,
    "MISSION_ITEM_INT": VehicleLink._on_mission_item,
    "MISSION_ITEM": VehicleLink._on_mission_item,
    "MISSION_CLEAR_ALL": VehicleLink._on_clear_all,
    "MISSION_SET_CURRENT": VehicleLink._on_set_current,
    "PARAM_REQUEST_LIST": VehicleLink._on_param_request_list,
    "PARAM_REQUEST_READ": VehicleLink._on_param_request_read,
    "PARAM_SET": VehicleLink._on_param_set,
    "COMMAND_LONG": VehicleLink._on_command,
    "COMMAND_INT": VehicleLink._on_command,
    "SET_MODE": VehicleLink._on_set_mode,
    "FILE_TRANSFER_PROTOCOL": VehicleLink._on_ftp,
}
