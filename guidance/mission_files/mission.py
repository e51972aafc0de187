"""The mission record, its one-line error, and the checks every reader applies.

A :class:`Mission` is a home point and at least two waypoints, each with its geodetic
position, its position in the local frame about home and its altitude above home. Every
source (a ``.plan`` file, a ``QGC WPL 110`` file, MAVLink items, points in the local frame)
is checked value by value (:func:`check_number` and its kin, :func:`classify_item`) and as
a path (:func:`build_mission`), and a problem raises :class:`MissionFileError` with one
line ``<file>: <item>: <problem>``.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from itertools import pairwise
from pathlib import Path

from guidance.geodesy import LocalFrame
from guidance.settings import LEG_TOLERANCE_M, GuidanceSettings

__all__ = ["ABSOLUTE_FRAMES", "DEFAULT_MIN_LEG_M", "MAX_RANGE_M", "NAV_WAYPOINT", "Mission",
           "MissionFileError", "Waypoint", "build_mission", "check_altitude", "check_integer",
           "check_latitude", "check_longitude", "check_number", "classify_item", "read_text"]

#: Farthest a waypoint may be from home, m. The tangent plane's horizontal error there is
#: 3 cm (see :mod:`guidance.geodesy`); farther, a flat-frame guidance is the wrong tool.
MAX_RANGE_M = 20_000.0
#: Two consecutive waypoints closer than this are the same waypoint, m.
_DUPLICATE_M = 0.01
#: Shortest leg accepted by default, m: the guidance's proximity radius.
DEFAULT_MIN_LEG_M = GuidanceSettings().proximity_radius_m

#: MAVLink's ``MAV_CMD_NAV_WAYPOINT``, the one command flown.
NAV_WAYPOINT = 16
_DO_JUMP = 177
#: MAVLink frames with a geodetic position: absolute (AMSL) and relative to home.
ABSOLUTE_FRAMES = {0: "GLOBAL", 5: "GLOBAL_INT"}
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


def check_number(source: str, item: str, name: str, value, *, low: float | None = None,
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


def check_latitude(source: str, item: str, value) -> float:
    """A latitude in [-90, 90] deg."""
    return check_number(source, item, "latitude", value, low=-90.0, high=90.0)


def check_longitude(source: str, item: str, value) -> float:
    """A longitude in [-180, 180] deg."""
    return check_number(source, item, "longitude", value, low=-180.0, high=180.0)


def check_altitude(source: str, item: str, value) -> float:
    """An altitude within 10 km, m."""
    return check_number(source, item, "altitude", value, low=-_MAX_ALTITUDE_M, high=_MAX_ALTITUDE_M)


def build_mission(source: str, home: tuple[float, float, float], count_item: str,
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


def classify_item(source: str, item: str, command: int, frame: int) -> str:
    """``"waypoint"``, ``"ignore"``, or a MissionFileError for what cannot be flown."""
    if command == NAV_WAYPOINT:
        if frame in ABSOLUTE_FRAMES or frame in _RELATIVE_FRAMES:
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


def read_text(path: Path) -> str:
    """The text of a mission file, or a MissionFileError (missing, not UTF-8, unreadable)."""
    try:
        return path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise MissionFileError(str(path), "file", "no such file") from None
    except UnicodeDecodeError:
        raise MissionFileError(str(path), "file", "not UTF-8 text") from None
    except OSError as exc:
        raise MissionFileError(str(path), "file", f"cannot read ({exc.strerror})") from None


def check_integer(source: str, item: str, name: str, value) -> int:
    """An integer (an integral float is one), or a MissionFileError naming it."""
    if isinstance(value, bool) or not isinstance(value, int | float) or value != int(value):
        raise MissionFileError(source, item, f"{name} is not an integer ({value!r})")
    return int(value)
