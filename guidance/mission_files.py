"""Mission files: QGroundControl ``.plan`` JSON and ``QGC WPL 110`` text in, ``.plan`` out.

A mission is a home point and at least two waypoints (MAVLink ``NAV_WAYPOINT``, command
16), each with its north and east in the local frame about home (see
:mod:`guidance.geodesy`) and its altitude above home. Horizontal positions are those of the
waypoint's point at home's height; altitudes come from the file: relative frames (3, 6)
as they are, absolute frames (0, 5, metres above mean sea level) minus home's altitude.

Items that are not positions and do not change the path (``DO_*`` and ``CONDITION_*``
commands, camera and gimbal commands) are skipped and listed in
:attr:`Mission.ignored_items`. Any other navigation command, ``DO_JUMP``, and QGC's complex
items (surveys, corridor scans) are rejected, since flying them as waypoints would change
the mission.

A malformed file raises :class:`MissionFileError` with one line
``<file>: <item>: <problem>``, for example
``urban.plan: mission.items[4]: latitude 95.0 is outside [-90, 90]``. The checks: valid
JSON or WPL text, required fields present, numbers that are numbers, finite, in range,
waypoints within 20 km of home, at least two waypoints, no waypoint repeating the one
before, and no leg shorter than the proximity radius (a shorter leg puts the next
waypoint inside the previous one's circle: both would be reached at once).
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from itertools import pairwise
from pathlib import Path

from guidance.geodesy import LocalFrame
from guidance.settings import LEG_TOLERANCE_M, GuidanceSettings

__all__ = ["MAX_RANGE_M", "Mission", "MissionFileError", "Waypoint", "load_mission",
           "mission_from_items", "mission_from_local", "read_plan", "read_wpl", "write_plan"]

#: Farthest a waypoint may be from home, m. The tangent plane's horizontal error there is
#: 3 cm (see :mod:`guidance.geodesy`); farther, a flat-frame guidance is the wrong tool.
MAX_RANGE_M = 20_000.0
#: Two consecutive waypoints closer than this are the same waypoint, m.
_DUPLICATE_M = 0.01
_DEFAULT_MIN_LEG_M = GuidanceSettings().proximity_radius_m

NAV_WAYPOINT = 16
_DO_JUMP = 177
#: MAVLink frames with a geodetic position: absolute (AMSL) and relative to home.
_ABSOLUTE_FRAMES = {0: "GLOBAL", 5: "GLOBAL_INT"}
_RELATIVE_FRAMES = {3: "GLOBAL_RELATIVE_ALT", 6: "GLOBAL_RELATIVE_ALT_INT"}
_TERRAIN_FRAMES = {10: "GLOBAL_TERRAIN_ALT", 11: "GLOBAL_TERRAIN_ALT_INT"}
#: MAV_CMD values below this are navigation commands (they move the aircraft).
_FIRST_NON_NAV_COMMAND = 100
#: Altitudes beyond this magnitude are taken as a mistake, m.
_MAX_ALTITUDE_M = 10_000.0


class MissionFileError(ValueError):
    """A mission file is malformed; the message is one line: file, item, problem.

    ``field`` names what is wrong when it is one value of one item (``"latitude"``,
    ``"longitude"``, ``"altitude"``, ``"frame"``, ``"command"``), None for the path as a
    whole or the file's structure: a ground station's upload is answered with it.
    """

    def __init__(self, source: str, item: str, problem: str, field: str | None = None) -> None:
        self.source, self.item, self.problem, self.field = source, item, problem, field
        super().__init__(f"{source}: {item}: {problem}")


@dataclass(frozen=True)
class Waypoint:
    """A mission waypoint.

    Attributes
    ----------
    item : str
        Where it is in the file (``mission.items[3]``, ``line 5``).
    lat_deg, lon_deg : float
        Geodetic position, deg.
    altitude_m : float
        Altitude above home, m.
    north_m, east_m : float
        Position in the local frame about home, m.
    """

    item: str
    lat_deg: float
    lon_deg: float
    altitude_m: float
    north_m: float
    east_m: float


@dataclass(frozen=True)
class Mission:
    """A home point and its waypoints, in file order.

    Attributes
    ----------
    source : str
        The file read, or a name for a mission built in memory.
    home_lat_deg, home_lon_deg : float
        Home, deg.
    home_altitude_m : float
        Home's altitude above mean sea level, m.
    waypoints : tuple of Waypoint
        At least two.
    cruise_speed_mps : float or None
        The file's cruise speed, if it gives one.
    ignored_items : tuple of str
        Items skipped as not part of the path, e.g. ``mission.items[2] (command 206)``.
    """

    source: str
    home_lat_deg: float
    home_lon_deg: float
    home_altitude_m: float
    waypoints: tuple[Waypoint, ...]
    cruise_speed_mps: float | None = None
    ignored_items: tuple[str, ...] = ()

    @property
    def frame(self) -> LocalFrame:
        """The local north-east-down frame about home."""
        return LocalFrame(self.home_lat_deg, self.home_lon_deg, self.home_altitude_m)

    @property
    def leg_lengths_m(self) -> tuple[float, ...]:
        """Horizontal length of each leg, waypoint ``i`` to ``i + 1``, m."""
        w = self.waypoints
        return tuple(math.hypot(b.north_m - a.north_m, b.east_m - a.east_m)
                     for a, b in pairwise(w))

    @property
    def path_length_m(self) -> float:
        """Length of the polygonal path from the first waypoint to the last, m."""
        return math.fsum(self.leg_lengths_m)

    def points(self) -> list[tuple[float, float, float]]:
        """``(north_m, east_m, altitude_m)`` of each waypoint."""
        return [(w.north_m, w.east_m, w.altitude_m) for w in self.waypoints]


# ---------------------------------------------------------------------------- validation


def _number(source: str, item: str, name: str, value, *, low: float | None = None,
            high: float | None = None) -> float:
    """A finite number in ``[low, high]``, or a MissionFileError naming it."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise MissionFileError(source, item, f"{name} is not a number ({value!r})", name)
    value = float(value)
    if not math.isfinite(value):
        raise MissionFileError(source, item, f"{name} is {value!r}, not a finite number", name)
    if (low is not None and value < low) or (high is not None and value > high):
        raise MissionFileError(source, item, f"{name} {value!r} is outside [{low:g}, {high:g}]",
                               name)
    return value


def _latitude(source: str, item: str, value) -> float:
    return _number(source, item, "latitude", value, low=-90.0, high=90.0)


def _longitude(source: str, item: str, value) -> float:
    return _number(source, item, "longitude", value, low=-180.0, high=180.0)


def _altitude(source: str, item: str, value) -> float:
    return _number(source, item, "altitude", value, low=-_MAX_ALTITUDE_M, high=_MAX_ALTITUDE_M)


def _build(source: str, home: tuple[float, float, float], count_item: str,
           entries: Sequence[tuple[str, float, float, float]], min_leg_m: float,
           cruise_speed_mps: float | None = None,
           ignored: Iterable[str] = ()) -> Mission:
    """Check the waypoints as a path and make the Mission.

    ``entries`` are ``(item, lat, lon, altitude above home)``, coordinates already checked
    one by one.
    """
    if len(entries) < 2:
        raise MissionFileError(source, count_item,
                               f"{len(entries)} waypoint(s); a mission needs at least 2")
    frame = LocalFrame(*home)
    waypoints: list[Waypoint] = []
    for item, lat, lon, altitude in entries:
        north, east, _ = frame.to_ned(lat, lon)
        distance = math.hypot(north, east)
        if distance > MAX_RANGE_M:
            raise MissionFileError(
                source, item, f"waypoint is {distance / 1000:.1f} km from home; the local "
                f"frame is valid within {MAX_RANGE_M / 1000:.0f} km")
        if waypoints:
            previous = waypoints[-1]
            leg = math.hypot(north - previous.north_m, east - previous.east_m)
            if leg < _DUPLICATE_M:
                raise MissionFileError(source, item,
                                       f"repeats the waypoint before it ({previous.item})")
            if leg < min_leg_m - LEG_TOLERANCE_M:
                raise MissionFileError(
                    source, item, f"leg from {previous.item} is {leg:.1f} m, shorter than the "
                    f"{min_leg_m:g} m proximity radius (it would start inside the circle of "
                    "the waypoint it ends at)")
        waypoints.append(Waypoint(item, lat, lon, altitude, north, east))
    return Mission(source, home[0], home[1], home[2], tuple(waypoints), cruise_speed_mps,
                   tuple(ignored))


def _classify(source: str, item: str, command: int, frame: int) -> str:
    """``"waypoint"``, ``"ignore"``, or a MissionFileError for what cannot be flown."""
    if command == NAV_WAYPOINT:
        if frame in _ABSOLUTE_FRAMES or frame in _RELATIVE_FRAMES:
            return "waypoint"
        if frame in _TERRAIN_FRAMES:
            raise MissionFileError(source, item, f"frame {frame} ({_TERRAIN_FRAMES[frame]}) "
                                   "needs terrain data; use a relative or absolute altitude",
                                   "frame")
        raise MissionFileError(source, item, f"frame {frame} is not a global frame "
                               "(expected 0, 3, 5 or 6)", "frame")
    if command == _DO_JUMP:
        raise MissionFileError(source, item, "DO_JUMP (177) is not supported; the guidance's "
                               "loop option repeats a mission", "command")
    if command < _FIRST_NON_NAV_COMMAND:
        raise MissionFileError(source, item, f"command {command} is a navigation command other "
                               f"than NAV_WAYPOINT ({NAV_WAYPOINT}); only waypoints are flown",
                               "command")
    return "ignore"


# ---------------------------------------------------------------------------- .plan


def _read_text(path: Path) -> str:
    try:
        return path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise MissionFileError(str(path), "file", "no such file") from None
    except UnicodeDecodeError:
        raise MissionFileError(str(path), "file", "not UTF-8 text") from None
    except OSError as exc:
        raise MissionFileError(str(path), "file", f"cannot read ({exc.strerror})") from None


def _integer(source: str, item: str, name: str, value) -> int:
    if isinstance(value, bool) or not isinstance(value, int | float) or value != int(value):
        raise MissionFileError(source, item, f"{name} is not an integer ({value!r})")
    return int(value)


def _parse_plan(source: str, text: str, min_leg_m: float) -> Mission:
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
    home_point = (_latitude(source, where, home[0]), _longitude(source, where, home[1]),
                  _altitude(source, where, home[2]))
    cruise = mission.get("cruiseSpeed")
    if cruise is not None:
        cruise = _number(source, "mission.cruiseSpeed", "cruise speed", cruise, low=0.0,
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
        command = _integer(source, item, "command", entry["command"])
        frame = _integer(source, item, "frame", entry["frame"])
        if _classify(source, item, command, frame) == "ignore":
            ignored.append(f"{item} (command {command})")
            continue
        params = entry["params"]
        if not isinstance(params, list) or len(params) != 7:
            raise MissionFileError(source, item, "params: expected a list of 7 values")
        altitude = _altitude(source, item, params[6])
        if frame in _ABSOLUTE_FRAMES:
            altitude -= home_point[2]
        entries.append((item, _latitude(source, item, params[4]),
                        _longitude(source, item, params[5]), altitude))
    return _build(source, home_point, "mission.items", entries, min_leg_m, cruise, ignored)


def read_plan(path: str | Path, *, min_leg_m: float = _DEFAULT_MIN_LEG_M) -> Mission:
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
    return _parse_plan(str(path), _read_text(path), min_leg_m)


# ---------------------------------------------------------------------------- QGC WPL 110

WPL_HEADER = "QGC WPL 110"


def _wpl_float(source: str, item: str, name: str, text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise MissionFileError(source, item, f"{name} is not a number ({text!r})") from None
    return value


def _parse_wpl(source: str, text: str, min_leg_m: float) -> Mission:
    lines = text.splitlines()
    if not lines or lines[0].strip() != WPL_HEADER:
        first = lines[0].strip() if lines else ""
        raise MissionFileError(source, "line 1", f"expected the header {WPL_HEADER!r}, "
                               f"got {first[:40]!r}")
    home_point = None
    entries, ignored = [], []
    sequence = 0
    for number, line in enumerate(lines[1:], start=2):
        if not line.strip():
            continue
        item = f"line {number}"
        fields = line.split()
        if len(fields) != 12:
            raise MissionFileError(source, item,
                                   f"expected 12 tab-separated fields, got {len(fields)}")
        values = [_wpl_float(source, item, name, field) for name, field in zip(
            ("index", "current", "frame", "command", "param1", "param2", "param3", "param4",
             "latitude", "longitude", "altitude", "autocontinue"), fields, strict=True)]
        index = _integer(source, item, "index", values[0])
        if index != sequence:
            raise MissionFileError(source, item, f"index {index} out of sequence "
                                   f"(expected {sequence})")
        sequence += 1
        frame = _integer(source, item, "frame", values[2])
        command = _integer(source, item, "command", values[3])
        if index == 0:  # line 0 is home, with its altitude above mean sea level
            home_point = (_latitude(source, item, values[8]),
                          _longitude(source, item, values[9]),
                          _altitude(source, item, values[10]))
            continue
        if _classify(source, item, command, frame) == "ignore":
            ignored.append(f"{item} (command {command})")
            continue
        altitude = _altitude(source, item, values[10])
        if frame in _ABSOLUTE_FRAMES:
            altitude -= home_point[2]
        entries.append((item, _latitude(source, item, values[8]),
                        _longitude(source, item, values[9]), altitude))
    if home_point is None:
        raise MissionFileError(source, "line 2", "missing the home line (index 0)")
    return _build(source, home_point, "file", entries, min_leg_m, None, ignored)


def read_wpl(path: str | Path, *, min_leg_m: float = _DEFAULT_MIN_LEG_M) -> Mission:
    """Read a ``QGC WPL 110`` text file (line 0 after the header is home).

    Parameters and errors as :func:`read_plan`.
    """
    path = Path(path)
    return _parse_wpl(str(path), _read_text(path), min_leg_m)


def load_mission(path: str | Path, *, min_leg_m: float = _DEFAULT_MIN_LEG_M) -> Mission:
    """Read a ``.plan`` or ``QGC WPL`` mission file, told apart by content, not by name.

    Parameters and errors as :func:`read_plan`.
    """
    path = Path(path)
    text = _read_text(path)
    if text.lstrip().startswith("QGC WPL"):
        return _parse_wpl(str(path), text, min_leg_m)
    return _parse_plan(str(path), text, min_leg_m)


# ---------------------------------------------------------------------------- MAVLink items


def mission_from_items(home: tuple[float, float, float],
                       items: Iterable[tuple[int, int, float, float, float]], *,
                       source: str = "<items>", first_seq: int = 1,
                       min_leg_m: float = _DEFAULT_MIN_LEG_M) -> Mission:
    """A mission from MAVLink mission items, checked as a file is.

    Parameters
    ----------
    home : (lat_deg, lon_deg, altitude_amsl_m)
        Home point.
    items : iterable of (command, frame, lat_deg, lon_deg, altitude_m)
        The items after home, in order; the altitude is read in the item's frame (relative
        frames above home, absolute ones above mean sea level).
    source : str, optional
        Name used in error messages and :attr:`Mission.source`.
    first_seq : int, optional
        Sequence number of the first item: items are named ``item <seq>`` in errors and
        :attr:`Waypoint.item` (1 when item 0 is home, as a ground station numbers them).

    Raises
    ------
    MissionFileError
        As for a file; ``item`` is ``home``, ``item <seq>`` or ``items`` (too few waypoints).
    """
    home = (_latitude(source, "home", home[0]), _longitude(source, "home", home[1]),
            _altitude(source, "home", home[2]))
    entries, ignored = [], []
    for seq, (command, frame, lat, lon, altitude) in enumerate(items, start=first_seq):
        item = f"item {seq}"
        command = _integer(source, item, "command", command)
        frame = _integer(source, item, "frame", frame)
        if _classify(source, item, command, frame) == "ignore":
            ignored.append(f"{item} (command {command})")
            continue
        altitude = _altitude(source, item, altitude)
        if frame in _ABSOLUTE_FRAMES:
            altitude -= home[2]
        entries.append((item, _latitude(source, item, lat), _longitude(source, item, lon),
                        altitude))
    return _build(source, home, "items", entries, min_leg_m, None, ignored)


# ---------------------------------------------------------------------------- building, writing


def mission_from_local(home: tuple[float, float, float],
                       points: Iterable[tuple[float, float, float]], *,
                       source: str = "<local>", cruise_speed_mps: float | None = None,
                       min_leg_m: float = _DEFAULT_MIN_LEG_M) -> Mission:
    """A mission from waypoints given in the local frame.

    Parameters
    ----------
    home : (lat_deg, lon_deg, altitude_amsl_m)
        Home point.
    points : iterable of (north_m, east_m, altitude_m)
        Waypoints about home, altitude above home.
    source : str, optional
        Name used in error messages and :attr:`Mission.source`.

    Raises
    ------
    MissionFileError
        As for a file; items are named ``waypoint 0``, ``waypoint 1``, ...
    """
    home = (_latitude(source, "home", home[0]), _longitude(source, "home", home[1]),
            _altitude(source, "home", home[2]))
    frame = LocalFrame(*home)
    entries = []
    for index, (north, east, altitude) in enumerate(points):
        item = f"waypoint {index}"
        north = _number(source, item, "north", north)
        east = _number(source, item, "east", east)
        lat, lon = frame.surface_point(north, east)
        entries.append((item, lat, lon, _altitude(source, item, altitude)))
    return _build(source, home, "waypoints", entries, min_leg_m, cruise_speed_mps)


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
