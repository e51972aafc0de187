"""QGroundControl ``.plan`` files: JSON in (simple items only), JSON out, atomically."""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path

from guidance.mission_files.mission import (
    ABSOLUTE_FRAMES,
    DEFAULT_MIN_LEG_M,
    NAV_WAYPOINT,
    Mission,
    MissionFileError,
    build_mission,
    check_altitude,
    check_integer,
    check_latitude,
    check_longitude,
    check_number,
    classify_item,
    read_text,
)
from guidance.settings import GuidanceSettings

__all__ = ["parse_plan", "plan_document", "read_plan", "write_plan"]


def parse_plan(source: str, text: str, min_leg_m: float) -> Mission:
    """The mission of the ``.plan`` JSON ``text`` read from ``source``."""
    try:
        document = json.loads(text)
    except json.JSONDecodeError as exc:
        raise MissionFileError(source, f"line {exc.lineno} column {exc.colno}",
                               f"invalid JSON ({exc.msg})") from None
    if not isinstance(document, dict):
        raise MissionFileError(source, "top level", "expected a JSON object")
    if document.get("fileType") != "Plan":
        raise MissionFileError(source, "fileType",
                               f"expected \"Plan\", got {document.get('fileType')!r}")
    mission = document.get("mission")
    if not isinstance(mission, dict):
        raise MissionFileError(source, "mission", "missing, or not an object")
    home = mission.get("plannedHomePosition")
    if not isinstance(home, list) or len(home) != 3:
        raise MissionFileError(source, "mission.plannedHomePosition",
                               "expected [latitude, longitude, altitude]")
    where = "mission.plannedHomePosition"
    home_point = (check_latitude(source, where, home[0]), check_longitude(source, where, home[1]),
                  check_altitude(source, where, home[2]))
    cruise = mission.get("cruiseSpeed")
    if cruise is not None:
        cruise = check_number(source, "mission.cruiseSpeed", "cruise speed", cruise, low=0.0,
                         high=100.0)
    items = mission.get("items")
    if not isinstance(items, list):
        raise MissionFileError(source, "mission.items", "missing, or not a list")
    entries, ignored = [], []
    for index, entry in enumerate(items):
        item = f"mission.items[{index}]"
        if not isinstance(entry, dict):
            raise MissionFileError(source, item, "expected an object")
        kind = entry.get("type")
        if kind == "ComplexItem":
            pattern = entry.get("complexItemType", "complex item")
            raise MissionFileError(source, item, f"{pattern} is a complex item, not supported; "
                                   "export the mission as waypoints")
        if kind != "SimpleItem":
            raise MissionFileError(source, item, f"type {kind!r} is not SimpleItem")
        for key in ("command", "frame", "params"):
            if key not in entry:
                raise MissionFileError(source, item, f"missing field {key!r}")
        command = check_integer(source, item, "command", entry["command"])
        frame = check_integer(source, item, "frame", entry["frame"])
        if classify_item(source, item, command, frame) == "ignore":
            ignored.append(f"{item} (command {command})")
            continue
        params = entry["params"]
        if not isinstance(params, list) or len(params) != 7:
            raise MissionFileError(source, item, "params: expected a list of 7 values")
        altitude = check_altitude(source, item, params[6])
        if frame in ABSOLUTE_FRAMES:
            altitude -= home_point[2]
        entries.append((item, check_latitude(source, item, params[4]),
                        check_longitude(source, item, params[5]), altitude))
    return build_mission(source, home_point, "mission.items", entries, min_leg_m, cruise, ignored)


def read_plan(path: str | Path, *, min_leg_m: float = DEFAULT_MIN_LEG_M) -> Mission:
    """Read a QGroundControl ``.plan`` file.

    Parameters
    ----------
    path : str or Path
        The file.
    min_leg_m : float, optional
        Shortest leg accepted, m: the guidance's proximity radius (20 m by default).

    Raises
    ------
    MissionFileError
        One line: the file, the item, the problem.
    """
    path = Path(path)
    return parse_plan(str(path), read_text(path), min_leg_m)


def plan_document(mission: Mission, *, cruise_speed_mps: float | None = None) -> dict:
    """The QGroundControl ``.plan`` JSON object of a mission (waypoints at relative
    altitude, frame 3, ``AltitudeMode`` 1, firmware MAV_AUTOPILOT_GENERIC, fixed wing)."""
    items = []
    for number, waypoint in enumerate(mission.waypoints, start=1):
        items.append({
            "AMSLAltAboveTerrain": None,
            "Altitude": waypoint.altitude_m,
            "AltitudeMode": 1,
            "autoContinue": True,
            "command": NAV_WAYPOINT,
            "doJumpId": number,
            "frame": 3,
            "params": [0, 0, 0, None, waypoint.lat_deg, waypoint.lon_deg, waypoint.altitude_m],
            "type": "SimpleItem",
        })
    speed = cruise_speed_mps if cruise_speed_mps is not None else mission.cruise_speed_mps
    return {
        "fileType": "Plan",
        "geoFence": {"circles": [], "polygons": [], "version": 2},
        "groundStation": "QGroundControl",
        "mission": {
            "cruiseSpeed": speed if speed is not None else GuidanceSettings().airspeed_mps,
            "firmwareType": 0,
            "globalPlanAltitudeMode": 1,
            "hoverSpeed": 5,
            "items": items,
            "plannedHomePosition": [mission.home_lat_deg, mission.home_lon_deg,
                                    mission.home_altitude_m],
            "vehicleType": 1,
            "version": 2,
        },
        "rallyPoints": {"points": [], "version": 2},
        "version": 1,
    }


def write_plan(mission: Mission, path: str | Path, *,
               cruise_speed_mps: float | None = None) -> Path:
    """Write a mission as a QGroundControl ``.plan`` file, atomically.

    The text goes to a temporary file in the same folder, then replaces ``path``: a reader
    never sees half a file. Returns the path written.
    """
    path = Path(path)
    text = json.dumps(plan_document(mission, cruise_speed_mps=cruise_speed_mps), indent=4,
                      allow_nan=False) + "\n"
    handle, temporary = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(handle, "w", encoding="utf-8") as stream:
            stream.write(text)
        os.replace(temporary, path)
    except BaseException:
        os.unlink(temporary)
        raise
    return path
