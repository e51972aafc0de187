"""Missions over MAVLink, in ArduPilot's convention: item 0 is home.

A mission of ``n`` waypoints is ``n + 1`` items: item 0 is home (``NAV_WAYPOINT`` in
``MAV_FRAME_GLOBAL``, its altitude above mean sea level), items 1..n the waypoints (frame
``GLOBAL_RELATIVE_ALT``, altitude above home). So are the files MAVProxy and Mission
Planner write (``QGC WPL 110``, line 0 home) and what they upload; ``MISSION_CURRENT``,
``MISSION_ITEM_REACHED`` and ``MISSION_SET_CURRENT`` number the waypoints the same way
(waypoint ``i`` of the guidance is item ``i + 1``).

QGroundControl talks to a ``MAV_AUTOPILOT_GENERIC`` vehicle in the MAVLink default instead:
no home item, item 0 is the first waypoint. A vehicle started with ``home_item=False``
(``campaigns.fly --no-home-item``) speaks that: uploads and downloads without home, home
placed under the first waypoint at 0 m above mean sea level, waypoint ``i`` is item ``i``.

An upload is checked whole before it is acknowledged (:func:`validate_upload`):

1. each item as a mission file's item is (:func:`guidance.mission_files.mission_from_items`):
   a waypoint in a global frame, coordinates in range, no navigation command other than a
   waypoint (``DO_*`` commands that do not move the aircraft are kept and skipped);
2. the path: at least two waypoints, none repeating the one before, within 20 km of home;
3. what the vehicle can fly with the parameters in use: altitudes within
   :data:`campaigns.sil.flight_modes.ALTITUDE_RANGE_M` above home, every leg at least
   ``WP_RADIUS`` long, a start the plant can be trimmed at.

A refused mission is answered with the ``MAV_MISSION_RESULT`` that names the problem
(``UNSUPPORTED_FRAME``, ``UNSUPPORTED``, ``INVALID_PARAM5_X`` / ``6_Y`` / ``7`` for a
latitude, longitude or altitude, ``INVALID`` for the path, ``NO_SPACE`` for more than
:data:`MAX_ITEMS`), never with ``ACCEPTED``, and a ``STATUSTEXT`` with the reason in one line.
"""

from __future__ import annotations

import math
import re

from campaigns.sil.flight_modes import ALTITUDE_RANGE_M
from campaigns.telemetry.mavlink import mavlink
from guidance.mission_files import MissionFileError, mission_from_items
from guidance.settings import LEG_TOLERANCE_M

__all__ = ["MAX_ITEMS", "MissionRejected", "check_count", "check_legs", "download_item",
           "item_count", "validate_upload"]

#: Most items an upload may have (home included).
MAX_ITEMS = 1000

_RESULT_OF_FIELD = {
    "frame": mavlink.MAV_MISSION_UNSUPPORTED_FRAME,
    "command": mavlink.MAV_MISSION_UNSUPPORTED,
    "latitude": mavlink.MAV_MISSION_INVALID_PARAM5_X,
    "longitude": mavlink.MAV_MISSION_INVALID_PARAM6_Y,
    "altitude": mavlink.MAV_MISSION_INVALID_PARAM7,
}
_ITEM = re.compile(r"item (\d+)$")


class MissionRejected(ValueError):
    """An upload the vehicle does not accept: the ``MAV_MISSION_RESULT`` to answer, the item
    at fault (None for the mission as a whole) and the reason (one line)."""

    def __init__(self, result: int, seq: int | None, reason: str) -> None:
        self.result, self.seq, self.reason = result, seq, reason
        where = "mission" if seq is None else f"item {seq}"
        super().__init__(f"{where}: {reason}")


def check_count(count: int, home_item: bool = True) -> None:
    """Raise MissionRejected if an upload of ``count`` items cannot be a mission."""
    if count > MAX_ITEMS:
        raise MissionRejected(mavlink.MAV_MISSION_NO_SPACE, None,
                              f"{count} items, at most {MAX_ITEMS}")
    if home_item and count < 3:
        raise MissionRejected(mavlink.MAV_MISSION_INVALID, None,
                              f"{count} items: home (item 0) and at least two waypoints")
    if count < 2:
        raise MissionRejected(mavlink.MAV_MISSION_INVALID, None,
                              f"{count} items: a mission needs at least two waypoints")


def validate_upload(items: list[dict], settings, check_start=None, home_item: bool = True):
    """The :class:`guidance.mission_files.Mission` of uploaded items (module docstring).

    Parameters
    ----------
    items : list of dict
        ``command``, ``frame``, ``x``, ``y`` (degE7), ``z`` (m) of items 0..n.
    settings : guidance.settings.GuidanceSettings
        The guidance the mission will be flown with (its proximity radius).
    check_start : callable, optional
        Called with the mission; raises ValueError if the flight cannot start with it
        (the plant's trim at the first waypoint).
    home_item : bool, optional
        Item 0 is home (ArduPilot); False: every item is part of the mission (MAVLink's
        default), home is under the first.

    Raises
    ------
    MissionRejected
    """
    check_count(len(items), home_item)
    home = items[0]
    if home_item and home["command"] != mavlink.MAV_CMD_NAV_WAYPOINT:
        raise MissionRejected(mavlink.MAV_MISSION_UNSUPPORTED, 0,
                              f"home (item 0) must be a NAV_WAYPOINT, got command "
                              f"{home['command']}")
    first = 1 if home_item else 0
    try:
        mission = mission_from_items(
            (home["x"] / 1e7, home["y"] / 1e7, home["z"] if home_item else 0.0),
            [(i["command"], i["frame"], i["x"] / 1e7, i["y"] / 1e7, i["z"])
             for i in items[first:]],
            source="uploaded mission", first_seq=first, min_leg_m=0.0)
    except MissionFileError as error:
        match = _ITEM.match(error.item)
        seq = int(match.group(1)) if match else (0 if error.item == "home" else None)
        raise MissionRejected(_RESULT_OF_FIELD.get(error.field, mavlink.MAV_MISSION_INVALID),
                              seq, error.problem) from None
    low, high = ALTITUDE_RANGE_M
    previous = None
    for waypoint in mission.waypoints:
        seq = int(_ITEM.match(waypoint.item).group(1))
        if not low <= waypoint.altitude_m <= high:
            raise MissionRejected(mavlink.MAV_MISSION_INVALID_PARAM7, seq,
                                  f"altitude {waypoint.altitude_m:g} m above home is outside "
                                  f"[{low:g}, {high:g}] m")
        if previous is not None:
            leg = math.hypot(waypoint.north_m - previous.north_m,
                             waypoint.east_m - previous.east_m)
            if leg < settings.proximity_radius_m - LEG_TOLERANCE_M:
                raise MissionRejected(
                    mavlink.MAV_MISSION_INVALID, seq,
                    f"leg from {previous.item} is {leg:.1f} m, shorter than WP_RADIUS "
                    f"{settings.proximity_radius_m:g} m")
        previous = waypoint
    if check_start is not None:
        try:
            check_start(mission)
        except ValueError as error:
            raise MissionRejected(mavlink.MAV_MISSION_INVALID, first,
                                  f"cannot start there: {error}") from None
    return mission


def check_legs(mission, radius_m: float, first_seq: int = 1) -> None:
    """Raise ValueError (one line, items numbered from ``first_seq``) if a leg of
    ``mission`` is shorter than a proximity radius of ``radius_m``."""
    waypoints = mission.waypoints
    for index, (a, b) in enumerate(zip(waypoints[:-1], waypoints[1:])):
        leg = math.hypot(b.north_m - a.north_m, b.east_m - a.east_m)
        if leg < radius_m - LEG_TOLERANCE_M:
            raise ValueError(f"WP_RADIUS {radius_m:g} m is longer than the {leg:.1f} m leg "
                             f"from item {index + first_seq} to item {index + first_seq + 1}")


def item_count(mission, home_item: bool = True) -> int:
    """Items of a mission's download: home (if ``home_item``) and its waypoints."""
    return len(mission.waypoints) + int(home_item)


def download_item(mission, seq: int, home_item: bool = True
                  ) -> tuple[int, int, float, float, float]:
    """``(frame, command, lat_deg, lon_deg, altitude_m)`` of item ``seq`` (0 home in
    ``MAV_FRAME_GLOBAL`` at its altitude above mean sea level if ``home_item``, then the
    waypoints in ``MAV_FRAME_GLOBAL_RELATIVE_ALT_INT`` above home). IndexError out of
    range."""
    if seq == 0 and home_item:
        return (mavlink.MAV_FRAME_GLOBAL, mavlink.MAV_CMD_NAV_WAYPOINT, mission.home_lat_deg,
                mission.home_lon_deg, mission.home_altitude_m)
    index = seq - int(home_item)
    if not 0 <= index < len(mission.waypoints):
        raise IndexError(seq)
    waypoint = mission.waypoints[index]
    return (mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, mavlink.MAV_CMD_NAV_WAYPOINT,
            waypoint.lat_deg, waypoint.lon_deg, waypoint.altitude_m)
