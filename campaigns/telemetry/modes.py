"""Flight modes as MAVLink carries them: ArduPlane's custom-mode numbers.

The heartbeat's ``custom_mode`` uses ArduPlane's numbering (AUTO 10, RTL 11, LOITER 12,
GUIDED 15) with ``MAV_MODE_FLAG_CUSTOM_MODE_ENABLED`` set. That convention, not PX4's, is
the one MAVProxy and pymavlink decode for a fixed wing that reports
``MAV_AUTOPILOT_GENERIC``: ``mavutil.mode_string_v10`` looks the number up in its ArduPlane
table by vehicle type whenever the autopilot is not PX4, where PX4's packed main/sub mode
(``0x04040000`` for AUTO.MISSION) would print as a bare number. A ground station that
speaks the convention expects, and the vehicle answers:

* ``MAV_CMD_DO_SET_MODE`` (param1 with the custom-mode flag, param2 the number; MAVProxy's
  ``mode RTL``) and the older ``SET_MODE`` message;
* ``MAV_CMD_NAV_RETURN_TO_LAUNCH``, ``MAV_CMD_NAV_LOITER_UNLIM`` and ``MAV_CMD_MISSION_START``
  as the RTL, LOITER and AUTO buttons;
* mission item 0 as home, in uploads and downloads (:mod:`campaigns.telemetry.missions`);
* ``MISSION_ITEM_INT`` with ``current = 2`` as "fly there" (GUIDED), answered by
  ``MISSION_ACK``, besides ``MAV_CMD_DO_REPOSITION``.

The same modes are also described by the standard-modes messages (``AVAILABLE_MODES`` on
request, ``CURRENT_MODE`` with each heartbeat), which name them for ground stations that do
not know ArduPlane's table (QGroundControl's standard-modes support).
"""

from __future__ import annotations

from campaigns.sil.flight_modes import FlightMode
from campaigns.telemetry.mavlink import mavlink

__all__ = ["CUSTOM_MODES", "MODE_NAMES", "STANDARD_MODES", "base_mode", "mode_for_custom",
           "mode_label"]

#: ArduPlane's custom-mode number of each flight mode.
CUSTOM_MODES: dict[FlightMode, int] = {FlightMode.AUTO: 10, FlightMode.RTL: 11,
                                       FlightMode.LOITER: 12, FlightMode.GUIDED: 15}
#: The name MAVProxy prints for each (pymavlink's ArduPlane table).
MODE_NAMES: dict[FlightMode, str] = {FlightMode.AUTO: "AUTO", FlightMode.RTL: "RTL",
                                     FlightMode.LOITER: "LOITER", FlightMode.GUIDED: "GUIDED"}
#: The standard mode of each, for ``AVAILABLE_MODES`` and ``CURRENT_MODE``.
STANDARD_MODES: dict[FlightMode, int] = {
    FlightMode.AUTO: mavlink.MAV_STANDARD_MODE_MISSION,
    FlightMode.RTL: mavlink.MAV_STANDARD_MODE_SAFE_RECOVERY,
    FlightMode.LOITER: mavlink.MAV_STANDARD_MODE_NON_STANDARD,
    FlightMode.GUIDED: mavlink.MAV_STANDARD_MODE_NON_STANDARD,
}
#: ArduPlane's other mode names by number, to say which mode a ground station asked for.
OTHER_ARDUPLANE_MODES = {0: "MANUAL", 1: "CIRCLE", 2: "STABILIZE", 3: "TRAINING", 4: "ACRO",
                         5: "FBWA", 6: "FBWB", 7: "CRUISE", 8: "AUTOTUNE", 13: "TAKEOFF",
                         14: "AVOID_ADSB", 16: "INITIALISING", 24: "THERMAL"}


def mode_for_custom(custom_mode: int) -> FlightMode | None:
    """The flight mode of an ArduPlane custom-mode number, None if the vehicle has none."""
    for mode, number in CUSTOM_MODES.items():
        if number == custom_mode:
            return mode
    return None


def mode_label(custom_mode: int) -> str:
    """A name for an ArduPlane custom-mode number (``mode 42`` if it has none)."""
    mode = mode_for_custom(custom_mode)
    if mode is not None:
        return MODE_NAMES[mode]
    return OTHER_ARDUPLANE_MODES.get(int(custom_mode), f"mode {int(custom_mode)}")


def base_mode(mode: FlightMode, armed: bool) -> int:
    """The heartbeat's ``base_mode``: custom mode enabled, stabilized and guided (the
    vehicle flies to positions it is given) in every mode, auto (it decides its own path)
    in AUTO and RTL, armed while it flies."""
    flags = (mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | mavlink.MAV_MODE_FLAG_STABILIZE_ENABLED
             | mavlink.MAV_MODE_FLAG_GUIDED_ENABLED)
    if mode in (FlightMode.AUTO, FlightMode.RTL):
        flags |= mavlink.MAV_MODE_FLAG_AUTO_ENABLED
    if armed:
        flags |= mavlink.MAV_MODE_FLAG_SAFETY_ARMED
    return flags
