"""MAVLink 2 telemetry of a simulated flight, and the vehicle's side of the ground-station
protocols, so that QGroundControl, Mission Planner or MAVProxy show it as a vehicle.

The simulated MH850 is system 1, component 1, a fixed wing with ``MAV_AUTOPILOT_GENERIC``,
armed, in auto mode.  Streams, by simulated time:

* ``HEARTBEAT`` at 1 Hz;
* ``SYS_STATUS`` and ``BATTERY_STATUS`` (voltage, current, remaining % from the battery
  model) at 1 Hz;
* ``ATTITUDE``, ``GLOBAL_POSITION_INT``, ``VFR_HUD`` and ``NAV_CONTROLLER_OUTPUT`` (the
  guidance's cross-track error, waypoint distance, altitude and airspeed errors) at 10 Hz;
* ``MISSION_CURRENT`` when the active waypoint changes (and with each heartbeat).

Answers, at any time: the mission download protocol (``MISSION_REQUEST_LIST`` ->
``MISSION_COUNT`` -> ``MISSION_REQUEST_INT`` / ``MISSION_REQUEST`` -> ``MISSION_ITEM_INT``
-> ``MISSION_ACK``) serving the flown mission; mission upload (``MISSION_COUNT`` ->
``MISSION_REQUEST_INT`` ... -> ``MISSION_ACK``), validated like a mission file, accepted only
while the vehicle waits for a mission; the parameter protocol (``PARAM_REQUEST_LIST``,
``PARAM_REQUEST_READ``, ``PARAM_SET``) for the guidance parameters of
:class:`ParameterTable`; ``AUTOPILOT_VERSION`` on request; ``COMMAND_ACK`` with
``MAV_RESULT_UNSUPPORTED`` for every other command.

Units are those of the MAVLink common definitions: degE7, mm, cm/s, cdeg, mV, cA, %.
A link with no ground station, a ground station that leaves and comes back, and garbage on
the link never touch the simulation: send errors are counted and swallowed, unparsable
bytes are dropped by pymavlink's robust parser.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

# pymavlink speaks MAVLink 1 unless this is set before its first import.
os.environ["MAVLINK20"] = "1"
from pymavlink import mavutil  # noqa: E402

mavlink = mavutil.mavlink

__all__ = [
    "ParameterTable",
    "Pacer",
    "TelemetrySample",
    "VehicleLink",
    "mission_from_items",
]

SYSTEM_ID = 1
COMPONENT_ID = 1
MAV_CMD_NAV_WAYPOINT = 16
_CUSTOM_MODE_AUTO = 0
_UPLOAD_RETRY_S = 1.0
_UPLOAD_MAX_RETRIES = 5


@dataclass
class ParameterTable:
    """The vehicle's parameters as a ground station sees them (name, value, unit).

    ``WP_RADIUS`` is the guidance's proximity radius [m], ``AIRSPD_CRUISE`` the cruise
    airspeed [m/s], ``NAV_MAX_CTE`` the no-correction zone (maximum acceptable cross-track
    error) [m].  They may be set while the vehicle waits for a mission and apply to the
    flight that follows; during a flight a ``PARAM_SET`` is answered with the value in use.
    """

    values: dict[str, float] = field(default_factory=dict)
    limits: dict[str, tuple[float, float]] = field(default_factory=dict)
    writable: bool = True

    @classmethod
    def for_guidance(cls, proximity_radius_m: float, airspeed_mps: float,
                     max_cte_m: float) -> ParameterTable:
        return cls(values={"WP_RADIUS": float(proximity_radius_m),
                           "AIRSPD_CRUISE": float(airspeed_mps),
                           "NAV_MAX_CTE": float(max_cte_m)},
                   limits={"WP_RADIUS": (5.0, 200.0), "AIRSPD_CRUISE": (9.0, 18.0),
                           "NAV_MAX_CTE": (0.0, 50.0)})

    @property
    def names(self) -> list[str]:
        return list(self.values)

    def set(self, name: str, value: float) -> bool:
        """Set ``name`` if writable, known and inside its limits; True if it changed."""
        if not self.writable or name not in self.values or not math.isfinite(value):
            return False
        low, high = self.limits.get(name, (-math.inf, math.inf))
        if not low <= value <= high:
            return False
        self.values[name] = float(value)
        return True


@dataclass(frozen=True, slots=True)
class TelemetrySample:
    """What the telemetry reports of one instant, SI (the SIL loop fills it at 10 Hz)."""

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


def mission_from_items(items: list[dict], source: str = "uploaded mission"):
    """A :class:`guidance.mission_files.Mission` from uploaded ``MISSION_ITEM_INT`` fields,
    validated exactly as a ``.plan`` file is (it is written as one and read back)."""
    from guidance.mission_files import read_plan

    waypoints = [i for i in items if i["command"] == MAV_CMD_NAV_WAYPOINT]
    if not waypoints:
        raise ValueError(f"{source}: no NAV_WAYPOINT items")
    home = waypoints[0]
    plan = {
        "fileType": "Plan", "version": 1, "groundStation": "mh850-smpc",
        "mission": {
            "version": 2, "firmwareType": mavlink.MAV_AUTOPILOT_GENERIC,
            "vehicleType": mavlink.MAV_TYPE_FIXED_WING, "cruiseSpeed": 13.5,
            "hoverSpeed": 0,
            "plannedHomePosition": [home["x"] / 1e7, home["y"] / 1e7, 0.0],
            "items": [{
                "type": "SimpleItem", "autoContinue": True, "command": i["command"],
                "doJumpId": n + 1, "frame": mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT,
                "params": [i["param1"], i["param2"], i["param3"], i["param4"],
                           i["x"] / 1e7, i["y"] / 1e7, i["z"]],
            } for n, i in enumerate(items)],
        },
        "geoFence": {"circles": [], "polygons": [], "version": 2},
        "rallyPoints": {"points": [], "version": 2},
    }
    with tempfile.TemporaryDirectory(prefix="mh850-upload-") as tmp:
        path = Path(tmp) / "uploaded.plan"
        path.write_text(json.dumps(plan))
        return read_plan(path)


class Pacer:
    """Keeps the wall clock ``speedup`` times faster than simulated time (1 = real time)."""

    def __init__(self, speedup: float) -> None:
        if not speedup > 0.0:
            raise ValueError("speedup must be positive")
        self.speedup = speedup
        self._wall0: float | None = None

    def wait(self, sim_time_s: float) -> None:
        now = time.monotonic()
        if self._wall0 is None:
            self._wall0 = now - sim_time_s / self.speedup
            return
        delay = self._wall0 + sim_time_s / self.speedup - now
        if delay > 0.0:
            time.sleep(delay)


class VehicleLink:
    """The simulated vehicle's end of a MAVLink connection.

    Parameters
    ----------
    url : str
        Any pymavlink connection string: ``udpout:127.0.0.1:14550`` (send to a ground
        station listening there), ``udpin:0.0.0.0:14550`` (wait for one), ``tcp:host:port``.
    mission : Mission or None
        The mission served to downloads; None while waiting for an upload.
    parameters : ParameterTable
        Parameters served by the parameter protocol.
    """

    def __init__(self, url: str, mission=None, parameters: ParameterTable | None = None) -> None:
        self.url = url
        self.connection = mavutil.mavlink_connection(
            url, source_system=SYSTEM_ID, source_component=COMPONENT_ID, autoreconnect=True)
        self.mav = self.connection.mav
        self.mission = mission
        self.parameters = parameters or ParameterTable()
        self.accept_uploads = mission is None
        self.uploaded = None          # the last mission accepted from a ground station
        self.upload_error = ""        # why the last upload was refused
        self.send_errors = 0
        self.received = 0
        self._upload: dict | None = None
        self._next_slow_s = 0.0
        self._next_fast_s = 0.0
        self._current_seq = -1
        self._peers: set[tuple[int, int]] = set()

    # --- sending ------------------------------------------------------------------------
    def _send(self, fn, *args) -> None:
        try:
            fn(*args)
        except OSError:  # nobody listening, a ground station gone: the flight goes on
            self.send_errors += 1

    def heartbeat(self) -> None:
        base_mode = (mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
                     | mavlink.MAV_MODE_FLAG_AUTO_ENABLED
                     | mavlink.MAV_MODE_FLAG_STABILIZE_ENABLED
                     | mavlink.MAV_MODE_FLAG_GUIDED_ENABLED)
        if self.mission is not None:
            base_mode |= mavlink.MAV_MODE_FLAG_SAFETY_ARMED
        state = mavlink.MAV_STATE_ACTIVE if self.mission is not None else mavlink.MAV_STATE_STANDBY
        self._send(self.mav.heartbeat_send, mavlink.MAV_TYPE_FIXED_WING,
                   mavlink.MAV_AUTOPILOT_GENERIC, base_mode, _CUSTOM_MODE_AUTO, state)

    def publish(self, sample: TelemetrySample) -> None:
        """Send what is due at ``sample.time_s``, then answer what came in."""
        t = sample.time_s
        if t + 1e-9 >= self._next_slow_s:
            self._next_slow_s = t + 1.0
            self.heartbeat()
            self._send_status(sample)
            if sample.active_waypoint >= 0:
                self._send_mission_current(sample.active_waypoint)
        if t + 1e-9 >= self._next_fast_s:
            self._next_fast_s = t + 0.1
            self._send_fast(sample)
        if sample.active_waypoint != self._current_seq and sample.active_waypoint >= 0:
            self._current_seq = sample.active_waypoint
            self._send_mission_current(sample.active_waypoint)
        self.poll()

    def _send_mission_current(self, seq: int) -> None:
        self._send(self.mav.mission_current_send, int(seq))

    def _send_status(self, s: TelemetrySample) -> None:
        sensors = (mavlink.MAV_SYS_STATUS_SENSOR_3D_GYRO | mavlink.MAV_SYS_STATUS_SENSOR_3D_ACCEL
                   | mavlink.MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE
                   | mavlink.MAV_SYS_STATUS_SENSOR_DIFFERENTIAL_PRESSURE
                   | mavlink.MAV_SYS_STATUS_SENSOR_GPS)
        voltage_mv = int(round(s.battery_voltage_v * 1000.0))
        current_ca = int(round(s.battery_current_a * 100.0))
        remaining = int(max(0, min(100, round(s.battery_remaining_pct))))
        self._send(self.mav.sys_status_send, sensors, sensors, sensors, 0, voltage_mv,
                   current_ca, remaining, 0, 0, 0, 0, 0, 0)
        cells = [min(voltage_mv, 65534)] + [65535] * 9
        self._send(self.mav.battery_status_send, 0, mavlink.MAV_BATTERY_FUNCTION_ALL,
                   mavlink.MAV_BATTERY_TYPE_LIPO, 32767, cells, current_ca,
                   int(round(s.battery_consumed_j / s.battery_voltage_v / 3.6))
                   if s.battery_voltage_v > 0 else -1,  # mAh from J at the present voltage
                   int(round(s.battery_consumed_j / 100.0)),  # hJ
                   remaining)

    def _send_fast(self, s: TelemetrySample) -> None:
        boot_ms = int(round(s.time_s * 1000.0))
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
        """Answer the messages waiting on the link (never blocks)."""
        for _ in range(max_messages):
            try:
                message = self.connection.recv_match(blocking=False)
            except (OSError, ValueError, mavlink.MAVError):
                return  # a broken datagram or a reset connection: drop it
            if message is None:
                break
            self.received += 1
            try:
                self._handle(message)
            except (OSError, ValueError, KeyError, IndexError):
                continue
        self._upload_timeouts()

    def _for_us(self, message) -> bool:
        target = getattr(message, "target_system", SYSTEM_ID)
        return target in (0, SYSTEM_ID)

    def _handle(self, message) -> None:
        kind = message.get_type()
        if kind == "BAD_DATA" or not self._for_us(message):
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
        if getattr(message, "mission_type", 0) != mavlink.MAV_MISSION_TYPE_MISSION:
            self._send(self.mav.mission_count_send, *self._peer(message), 0,
                       message.mission_type)
            return
        count = len(self.mission.waypoints) if self.mission is not None else 0
        self._send(self.mav.mission_count_send, *self._peer(message), count,
                   mavlink.MAV_MISSION_TYPE_MISSION)

    def _on_request_item(self, message) -> None:
        seq = message.seq
        if self.mission is None or not 0 <= seq < len(self.mission.waypoints):
            self._send(self.mav.mission_ack_send, *self._peer(message),
                       mavlink.MAV_MISSION_INVALID_SEQUENCE, mavlink.MAV_MISSION_TYPE_MISSION)
            return
        w = self.mission.waypoints[seq]
        self._send(self.mav.mission_item_int_send, *self._peer(message), seq,
                   mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, MAV_CMD_NAV_WAYPOINT,
                   int(seq == max(self._current_seq, 0)), 1, 0.0, 0.0, 0.0, math.nan,
                   int(round(w.lat_deg * 1e7)), int(round(w.lon_deg * 1e7)), w.altitude_m,
                   mavlink.MAV_MISSION_TYPE_MISSION)

    def _on_mission_ack(self, message) -> None:
        pass  # the end of a download; nothing to do

    # mission upload
    def _on_mission_count(self, message) -> None:
        if getattr(message, "mission_type", 0) != mavlink.MAV_MISSION_TYPE_MISSION:
            self._send(self.mav.mission_ack_send, *self._peer(message),
                       mavlink.MAV_MISSION_UNSUPPORTED, message.mission_type)
            return
        if not self.accept_uploads:
            self.upload_error = "a mission is being flown"
            self._send(self.mav.mission_ack_send, *self._peer(message),
                       mavlink.MAV_MISSION_DENIED, mavlink.MAV_MISSION_TYPE_MISSION)
            return
        if message.count < 2:
            self.upload_error = f"{message.count} items: a mission needs two waypoints"
            self._send(self.mav.mission_ack_send, *self._peer(message),
                       mavlink.MAV_MISSION_INVALID, mavlink.MAV_MISSION_TYPE_MISSION)
            return
        self._upload = {"peer": self._peer(message), "count": message.count, "items": {},
                        "asked_s": 0.0, "retries": 0}
        self._ask_next()

    def _ask_next(self) -> None:
        upload = self._upload
        seq = len(upload["items"])
        upload["asked_s"] = time.monotonic()
        self._send(self.mav.mission_request_int_send, *upload["peer"], seq,
                   mavlink.MAV_MISSION_TYPE_MISSION)

    def _on_mission_item(self, message) -> None:
        upload = self._upload
        if upload is None or self._peer(message) != upload["peer"]:
            return
        seq = message.seq
        if seq != len(upload["items"]):
            return  # a duplicate or out of order: ask again on the timeout
        if message.get_type() == "MISSION_ITEM":  # float degrees, the older message
            x, y = int(round(message.x * 1e7)), int(round(message.y * 1e7))
        else:
            x, y = message.x, message.y
        upload["items"][seq] = {"command": message.command, "frame": message.frame,
                                "param1": message.param1, "param2": message.param2,
                                "param3": message.param3, "param4": message.param4,
                                "x": x, "y": y, "z": message.z}
        upload["retries"] = 0
        if len(upload["items"]) < upload["count"]:
            self._ask_next()
            return
        self._upload = None
        items = [upload["items"][i] for i in range(upload["count"])]
        try:
            mission = mission_from_items(items)
        except ValueError as error:
            self.upload_error = str(error)
            self._send(self.mav.mission_ack_send, *upload["peer"], mavlink.MAV_MISSION_INVALID,
                       mavlink.MAV_MISSION_TYPE_MISSION)
            return
        self.uploaded = mission
        self.upload_error = ""
        self._send(self.mav.mission_ack_send, *upload["peer"], mavlink.MAV_MISSION_ACCEPTED,
                   mavlink.MAV_MISSION_TYPE_MISSION)

    def _upload_timeouts(self) -> None:
        upload = self._upload
        if upload is None or time.monotonic() - upload["asked_s"] < _UPLOAD_RETRY_S:
            return
        upload["retries"] += 1
        if upload["retries"] > _UPLOAD_MAX_RETRIES:
            self._upload = None
            self.upload_error = "the ground station stopped sending items"
            self._send(self.mav.mission_ack_send, *upload["peer"],
                       mavlink.MAV_MISSION_OPERATION_CANCELLED, mavlink.MAV_MISSION_TYPE_MISSION)
            return
        self._ask_next()

    # parameters
    def _send_param(self, name: str) -> None:
        names = self.parameters.names
        self._send(self.mav.param_value_send, name.encode("ascii"),
                   float(self.parameters.values[name]), mavlink.MAV_PARAM_TYPE_REAL32,
                   len(names), names.index(name))

    def _on_param_request_list(self, message) -> None:
        for name in self.parameters.names:
            self._send_param(name)

    @staticmethod
    def _param_name(raw) -> str:
        if isinstance(raw, bytes):
            raw = raw.decode("ascii", "replace")
        return raw.rstrip("\x00")

    def _on_param_request_read(self, message) -> None:
        names = self.parameters.names
        name = self._param_name(message.param_id)
        if message.param_index >= 0:
            if message.param_index < len(names):
                self._send_param(names[message.param_index])
        elif name in names:
            self._send_param(name)

    def _on_param_set(self, message) -> None:
        name = self._param_name(message.param_id)
        if name in self.parameters.values:
            self.parameters.set(name, float(message.param_value))
            self._send_param(name)  # the value in use, changed or not

    # commands
    def _on_command_long(self, message) -> None:
        command = message.command
        wants_version = (command == mavlink.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES
                         or (command == mavlink.MAV_CMD_REQUEST_MESSAGE
                             and int(message.param1) == mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION))
        result = mavlink.MAV_RESULT_ACCEPTED if wants_version else mavlink.MAV_RESULT_UNSUPPORTED
        self._send(self.mav.command_ack_send, command, result, 0, 0, *self._peer(message))
        if wants_version:
            self._send_version()

    def _send_version(self) -> None:
        capabilities = (mavlink.MAV_PROTOCOL_CAPABILITY_MISSION_INT
                        | mavlink.MAV_PROTOCOL_CAPABILITY_PARAM_FLOAT
                        | mavlink.MAV_PROTOCOL_CAPABILITY_MAVLINK2)
        self._send(self.mav.autopilot_version_send, capabilities, 0x00010000, 0, 0, 0,
                   [0] * 8, [0] * 8, [0] * 8, 0, 0, 850)

    def close(self) -> None:
        try:
            self.connection.close()
        except OSError:
            pass


_HANDLERS = {
    "MISSION_REQUEST_LIST": VehicleLink._on_request_list,
    "MISSION_REQUEST_INT": VehicleLink._on_request_item,
    "MISSION_REQUEST": VehicleLink._on_request_item,
    "MISSION_ACK": VehicleLink._on_mission_ack,
    "MISSION_COUNT": VehicleLink._on_mission_count,
    "MISSION_ITEM_INT": VehicleLink._on_mission_item,
    "MISSION_ITEM": VehicleLink._on_mission_item,
    "PARAM_REQUEST_LIST": VehicleLink._on_param_request_list,
    "PARAM_REQUEST_READ": VehicleLink._on_param_request_read,
    "PARAM_SET": VehicleLink._on_param_set,
    "COMMAND_LONG": VehicleLink._on_command_long,
}
