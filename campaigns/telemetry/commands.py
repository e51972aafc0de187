"""Commands a ground station sends, and the ``COMMAND_ACK`` each gets.

Every ``COMMAND_LONG`` and ``COMMAND_INT`` addressed to the vehicle is answered, never
ignored: ``ACCEPTED`` when done, ``DENIED`` when the vehicle knows the command but not
these parameters (or a campaign's flight may not be changed), ``TEMPORARILY_REJECTED`` when
there is no flight to command yet, ``UNSUPPORTED`` for a command it does not know. A
refusal also sends a ``STATUSTEXT`` with the reason.

==================================  =====================================================
command                             what the vehicle does
==================================  =====================================================
``DO_SET_MODE`` (176), ``SET_MODE``  AUTO resumes the mission, RTL flies home and circles
                                    it, LOITER circles where the aircraft is, GUIDED
                                    circles where it is until told where to go (ArduPlane
                                    custom-mode numbers, :mod:`campaigns.telemetry.modes`)
``NAV_RETURN_TO_LAUNCH`` (20)       RTL
``NAV_LOITER_UNLIM`` (17)           LOITER here, or at param5/6 (lat, lon) if given;
                                    param3 the radius (negative: counter-clockwise)
``MISSION_START`` (300)             AUTO, from item param1 if it is not 0 (else from where
                                    the mission was left)
``DO_PAUSE_CONTINUE`` (193)         param1 0: LOITER here; 1: AUTO
``DO_SET_MISSION_CURRENT`` (224)    jump to item param1 (home, item 0, means item 1); flown
                                    now in AUTO, where AUTO resumes otherwise
``DO_CHANGE_SPEED`` (178)           param1 0 (airspeed): param2 becomes ``AIRSPD_CRUISE``
``DO_REPOSITION`` (192)             GUIDED: fly to x, y (at z, or the present altitude if
                                    NaN) and circle it, radius param3 (0: ``WP_LOITER_RAD``,
                                    negative: counter-clockwise); needs the change-mode flag
                                    in param2 unless already GUIDED
``COMPONENT_ARM_DISARM`` (400)      arm: already armed in flight; disarm in flight only
                                    forced (param2 21196), which ends the flight
``REQUEST_MESSAGE`` (512)           AUTOPILOT_VERSION, HOME_POSITION, AVAILABLE_MODES
                                    (param2: index, 0 all), CURRENT_MODE, MISSION_CURRENT
``GET_HOME_POSITION`` (410)         HOME_POSITION
``REQUEST_AUTOPILOT_CAPABILITIES``  AUTOPILOT_VERSION
==================================  =====================================================

Positions in a ``COMMAND_LONG`` are degrees in param5/6 and an altitude above home in
param7; in a ``COMMAND_INT`` degE7 in x, y and z in the command's frame (a global frame:
above mean sea level, or above home for the relative ones).
"""

from __future__ import annotations

import math

from campaigns.sil.flight_modes import FlightMode
from campaigns.telemetry.mavlink import mavlink
from campaigns.telemetry.modes import CUSTOM_MODES, MODE_NAMES, mode_for_custom, mode_label

__all__ = ["after_ack", "execute", "guided_item", "set_current", "set_mode"]

ACCEPTED = mavlink.MAV_RESULT_ACCEPTED
DENIED = mavlink.MAV_RESULT_DENIED
REJECTED = mavlink.MAV_RESULT_TEMPORARILY_REJECTED
UNSUPPORTED = mavlink.MAV_RESULT_UNSUPPORTED
#: param2 of a forced disarm (MAVLink's magic number).
FORCE_DISARM = 21196
_INT32_MAX = 2**31 - 1
_ABSOLUTE = {mavlink.MAV_FRAME_GLOBAL, mavlink.MAV_FRAME_GLOBAL_INT}
_RELATIVE = {mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT, mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT}


class _Refused(Exception):
    """A command refused: its result and the reason."""

    def __init__(self, result: int, reason: str) -> None:
        super().__init__(reason)
        self.result, self.reason = result, reason


def _navigator(link):
    """The flight's navigator, or _Refused when there is nothing to command."""
    if link.read_only_reason:
        raise _Refused(DENIED, link.read_only_reason)
    if not link.flying or link.navigator is None or link.navigator.last_nav is None:
        raise _Refused(REJECTED, "no flight in progress: upload a mission first")
    return link.navigator


def _args(message) -> dict:
    """The command's parameters: p1..p4, lat/lon (deg, NaN if not given), z and frame."""
    if message.get_type() == "COMMAND_INT":
        x, y = message.x, message.y
        given = not (x == _INT32_MAX or y == _INT32_MAX or (x == 0 and y == 0))
        return {"p1": message.param1, "p2": message.param2, "p3": message.param3,
                "p4": message.param4, "lat": x / 1e7 if given else math.nan,
                "lon": y / 1e7 if given else math.nan, "z": message.z, "frame": message.frame}
    lat, lon = message.param5, message.param6
    given = math.isfinite(lat) and math.isfinite(lon) and not (lat == 0 and lon == 0)
    return {"p1": message.param1, "p2": message.param2, "p3": message.param3,
            "p4": message.param4, "lat": lat if given else math.nan,
            "lon": lon if given else math.nan, "z": message.param7,
            "frame": mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT}


def _altitude_above_home(link, z: float, frame: int) -> float | None:
    """Altitude above home of ``z`` in ``frame``; None for NaN (keep the present one)."""
    if not math.isfinite(z):
        return None
    if frame in _ABSOLUTE:
        return z - link.mission.home_altitude_m
    if frame in _RELATIVE:
        return z
    raise _Refused(DENIED, f"frame {frame} not supported: use a global frame "
                           "(absolute or relative altitude)")


def _point(link, lat: float, lon: float) -> tuple[float, float]:
    """``(north, east)`` of a geodetic point in the mission's frame."""
    if not (-90.0 <= lat <= 90.0 and -180.0 <= lon <= 180.0):
        raise _Refused(DENIED, f"position {lat!r}, {lon!r} is not a latitude and longitude")
    north, east, _ = link.mission.frame.to_ned(lat, lon)
    return north, east


def _radius(value: float) -> tuple[float | None, bool]:
    """Loiter radius and direction from a signed radius parameter (0, NaN: default)."""
    if not math.isfinite(value) or value == 0.0:
        return None, True
    return abs(value), value > 0.0


def _enter(link, mode: FlightMode) -> str:
    """Switch to ``mode`` (the text to say), or _Refused."""
    navigator = _navigator(link)
    if navigator.mode is mode:
        return ""
    try:
        if mode is FlightMode.AUTO:
            if navigator.mission_done:
                raise _Refused(DENIED, "the mission is complete: jump to a waypoint first")
            navigator.resume()
        elif mode is FlightMode.RTL:
            navigator.return_home()
        elif mode is FlightMode.LOITER:
            navigator.loiter_here()
        else:  # GUIDED without a target: circle here until told where to go
            nav = navigator.last_nav
            navigator.reposition(nav.north_m, nav.east_m)
    except ValueError as error:
        raise _Refused(DENIED, str(error)) from None
    return f"mode {MODE_NAMES[mode]}"


def set_mode(link, base: int, custom: int) -> tuple[int, str]:
    """``DO_SET_MODE`` / ``SET_MODE``: (result, text)."""
    try:
        if base & mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED:
            mode = mode_for_custom(custom)
            if mode is None:
                raise _Refused(DENIED, f"mode {mode_label(custom)} is not flown by the "
                               f"simulation (modes: {', '.join(MODE_NAMES.values())})")
        elif base & mavlink.MAV_MODE_FLAG_AUTO_ENABLED:
            mode = FlightMode.AUTO
        else:
            raise _Refused(DENIED, f"base mode {base:#x} is not flown by the simulation: "
                           "set a custom mode (AUTO, RTL, LOITER, GUIDED)")
        return ACCEPTED, _enter(link, mode)
    except _Refused as refused:
        return refused.result, refused.reason


def set_current(link, seq: int) -> tuple[int, str]:
    """Jump to mission item ``seq`` (home, item 0 in ArduPilot's convention, is taken as the
    first waypoint): (result, text)."""
    try:
        navigator = _navigator(link)
        first, count = link.first_seq, len(link.mission.waypoints)
        if not 0 <= seq < count + first:
            raise _Refused(DENIED, f"item {seq}: the mission's waypoints are items "
                           f"{first}..{count + first - 1}")
        seq = max(seq, first)
        navigator.set_target(seq - first)
    except _Refused as refused:
        return refused.result, refused.reason
    link.send_mission_current(seq - first)
    return ACCEPTED, f"flying to item {seq}"


def _reposition(link, lat: float, lon: float, z: float, frame: int, radius_param: float,
                mode: FlightMode = FlightMode.GUIDED) -> str:
    navigator = _navigator(link)
    nav = navigator.last_nav
    if math.isfinite(lat) and math.isfinite(lon):
        north, east = _point(link, lat, lon)
    else:
        north, east = nav.north_m, nav.east_m
    altitude = _altitude_above_home(link, z, frame)
    radius, clockwise = _radius(radius_param)
    try:
        navigator.reposition(north, east, altitude, radius, clockwise, mode)
    except ValueError as error:
        raise _Refused(DENIED, str(error)) from None
    return (f"{MODE_NAMES[mode]}: circling {math.hypot(north - nav.north_m, east - nav.east_m):.0f}"
            f" m away at {navigator.loiter.altitude_m:.0f} m")


def guided_item(link, frame: int, x: float, y: float, z: float) -> int:
    """A ``MISSION_ITEM`` with ``current = 2`` (fly there, ArduPilot's guided point): the
    MAV_MISSION_RESULT to answer with (a refusal also says why)."""
    try:
        text = _reposition(link, x / 1e7, y / 1e7, z, frame, 0.0)
    except _Refused as refused:
        link.refuse(f"guided point refused: {refused.reason}")
        return (mavlink.MAV_MISSION_DENIED if refused.result == DENIED
                else mavlink.MAV_MISSION_ERROR)
    link.statustext(mavlink.MAV_SEVERITY_INFO, text)
    return mavlink.MAV_MISSION_ACCEPTED


def _change_speed(link, a: dict) -> str:
    if int(a["p1"]) != 0:
        raise _Refused(DENIED, f"speed type {int(a['p1'])} not supported: the vehicle takes "
                       "an airspeed (type 0)")
    speed = a["p2"]
    if speed in (-1.0, -2.0):  # no change / back to the default: the parameter stays
        return ""
    reason = link.set_parameter("AIRSPD_CRUISE", float(speed))
    if reason:
        raise _Refused(DENIED, f"airspeed not changed: {reason}")
    return f"airspeed {speed:g} m/s"  # AIRSPD_CRUISE is echoed after the ack


def _arm_disarm(link, a: dict) -> str:
    if a["p1"] == 1.0:
        if link.flying:
            return ""
        raise _Refused(REJECTED, "the vehicle arms when it starts a mission: upload one")
    if a["p1"] != 0.0:
        raise _Refused(DENIED, f"param1 {a['p1']!r}: 1 arms, 0 disarms")
    if not link.flying:
        return ""
    if int(a["p2"]) != FORCE_DISARM:
        raise _Refused(DENIED, f"disarm in flight needs force (param2 {FORCE_DISARM})")
    _navigator(link).stop()
    return "disarmed: flight ended by the ground station"


def _request(link, a: dict) -> str:
    wanted = int(a["p1"])
    if wanted == mavlink.MAVLINK_MSG_ID_HOME_POSITION and link.mission is None:
        raise _Refused(REJECTED, "")  # asked again and again until there is one: no text
    if wanted == mavlink.MAVLINK_MSG_ID_AVAILABLE_MODES:
        index = int(a["p2"])
        if not 0 <= index <= len(CUSTOM_MODES):
            raise _Refused(DENIED, f"mode index {index}: 0 (all) or 1..{len(CUSTOM_MODES)}")
    elif wanted not in _REQUESTABLE:
        # ground stations probe for optional messages as they connect: deny without a text
        raise _Refused(DENIED, "")
    return ""


_REQUESTABLE = {mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION, mavlink.MAVLINK_MSG_ID_HOME_POSITION,
                mavlink.MAVLINK_MSG_ID_AVAILABLE_MODES, mavlink.MAVLINK_MSG_ID_CURRENT_MODE,
                mavlink.MAVLINK_MSG_ID_MISSION_CURRENT}


def execute(link, message) -> tuple[int, str]:
    """Carry out a ``COMMAND_LONG`` / ``COMMAND_INT``: (result, text to say, '' if none)."""
    command = message.command
    a = _args(message)
    try:
        if command == mavlink.MAV_CMD_DO_SET_MODE:
            return set_mode(link, int(a["p1"]), int(a["p2"]))
        if command == mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH:
            return ACCEPTED, _enter(link, FlightMode.RTL)
        if command == mavlink.MAV_CMD_NAV_LOITER_UNLIM:
            radius_given = math.isfinite(a["p3"]) and a["p3"] != 0.0
            if math.isfinite(a["lat"]) or radius_given:
                return ACCEPTED, _reposition(link, a["lat"], a["lon"], a["z"], a["frame"],
                                             a["p3"], FlightMode.LOITER)
            return ACCEPTED, _enter(link, FlightMode.LOITER)
        if command == mavlink.MAV_CMD_MISSION_START:
            navigator = _navigator(link)
            offset, count = link.first_seq, len(link.mission.waypoints)
            first, last = int(a["p1"]), int(a["p2"])
            final = count + offset - 1
            if last not in (0, final) or not 0 <= first <= final:
                raise _Refused(DENIED, f"items {first}..{last}: the mission flies from an "
                               f"item in {offset}..{final} to its end")
            if first >= max(offset, 1):  # 0: where it was going
                navigator.set_target(first - offset)
            text = _enter(link, FlightMode.AUTO)
            return ACCEPTED, text or (f"flying to item {first}" if first >= 1 else "")
        if command == mavlink.MAV_CMD_DO_PAUSE_CONTINUE:
            if a["p1"] == 0.0:
                return ACCEPTED, _enter(link, FlightMode.LOITER)
            if a["p1"] == 1.0:
                return ACCEPTED, _enter(link, FlightMode.AUTO)
            raise _Refused(DENIED, f"param1 {a['p1']!r}: 0 pauses, 1 continues")
        if command == mavlink.MAV_CMD_DO_SET_MISSION_CURRENT:
            return set_current(link, int(a["p1"]))
        if command == mavlink.MAV_CMD_DO_CHANGE_SPEED:
            return ACCEPTED, _change_speed(link, a)
        if command == mavlink.MAV_CMD_DO_REPOSITION:
            navigator = _navigator(link)
            if a["p1"] > 0.0:
                raise _Refused(DENIED, "a ground speed for the reposition is not supported "
                               "(param1 -1)")
            if (not int(a["p2"]) & mavlink.MAV_DO_REPOSITION_FLAGS_CHANGE_MODE
                    and navigator.mode is not FlightMode.GUIDED):
                raise _Refused(DENIED, "not in GUIDED: set the change-mode flag (param2 1)")
            return ACCEPTED, _reposition(link, a["lat"], a["lon"], a["z"], a["frame"], a["p3"])
        if command == mavlink.MAV_CMD_COMPONENT_ARM_DISARM:
            return ACCEPTED, _arm_disarm(link, a)
        if command == mavlink.MAV_CMD_REQUEST_MESSAGE:
            return ACCEPTED, _request(link, a)
        if command == mavlink.MAV_CMD_GET_HOME_POSITION:
            # ground stations ask every few seconds until they have it: no text
            return (ACCEPTED if link.mission is not None else REJECTED), ""
        if command == mavlink.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES:
            return ACCEPTED, ""
    except _Refused as refused:
        return refused.result, refused.reason
    return UNSUPPORTED, ""


def after_ack(link, message, result: int) -> None:
    """Send what an accepted request asked for (after its COMMAND_ACK)."""
    if result != ACCEPTED:
        return
    command = message.command
    wanted = None
    if command == mavlink.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES:
        wanted = mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION
    elif command == mavlink.MAV_CMD_GET_HOME_POSITION:
        wanted = mavlink.MAVLINK_MSG_ID_HOME_POSITION
    elif command == mavlink.MAV_CMD_REQUEST_MESSAGE:
        wanted = int(message.param1)
    elif command == mavlink.MAV_CMD_DO_CHANGE_SPEED:
        link.send_param("AIRSPD_CRUISE")  # the parameter it changed, for the GCS's list
    if wanted == mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION:
        link.send_version()
    elif wanted == mavlink.MAVLINK_MSG_ID_HOME_POSITION:
        link.send_home()
    elif wanted == mavlink.MAVLINK_MSG_ID_AVAILABLE_MODES:
        index = int(message.param2)
        for i in (range(1, len(CUSTOM_MODES) + 1) if index == 0 else (index,)):
            link.send_available_mode(i)
    elif wanted == mavlink.MAVLINK_MSG_ID_CURRENT_MODE:
        link.heartbeat()
    elif wanted == mavlink.MAVLINK_MSG_ID_MISSION_CURRENT:
        target = link.navigator.target if link.navigator is not None else -1
        link.send_mission_current(max(target, 0))
