"""Missions built in memory: from MAVLink mission items (a ground station's upload) and from
points of the local frame, checked as a file is."""

from __future__ import annotations

from collections.abc import Iterable

from guidance.geodesy import LocalFrame
from guidance.mission_files.mission import (
    ABSOLUTE_FRAMES,
    DEFAULT_MIN_LEG_M,
    Mission,
    build_mission,
    check_altitude,
    check_integer,
    check_latitude,
    check_longitude,
    check_number,
    classify_item,
)

__all__ = ["mission_from_items", "mission_from_local"]


def mission_from_items(home: tuple[float, float, float],
                       items: Iterable[tuple[int, int, float, float, float]], *,
                       source: str = "<items>", first_seq: int = 1,
                       min_leg_m: float = DEFAULT_MIN_LEG_M) -> Mission:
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
    home = (check_latitude(source, "home", home[0]), check_longitude(source, "home", home[1]),
            check_altitude(source, "home", home[2]))
    entries, ignored = [], []
    for seq, (command, frame, lat, lon, altitude) in enumerate(items, start=first_seq):
        item = f"item {seq}"
        command = check_integer(source, item, "command", command)
        frame = check_integer(source, item, "frame", frame)
        if classify_item(source, item, command, frame) == "ignore":
            ignored.append(f"{item} (command {command})")
            continue
        altitude = check_altitude(source, item, altitude)
        if frame in ABSOLUTE_FRAMES:
            altitude -= home[2]
        entries.append((item, check_latitude(source, item, lat), check_longitude(source, item, lon),
                        altitude))
    return build_mission(source, home, "items", entries, min_leg_m, None, ignored)


def mission_from_local(home: tuple[float, float, float],
                       points: Iterable[tuple[float, float, float]], *,
                       source: str = "<local>", cruise_speed_mps: float | None = None,
                       min_leg_m: float = DEFAULT_MIN_LEG_M) -> Mission:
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
    home = (check_latitude(source, "home", home[0]), check_longitude(source, "home", home[1]),
            check_altitude(source, "home", home[2]))
    frame = LocalFrame(*home)
    entries = []
    for index, (north, east, altitude) in enumerate(points):
        item = f"waypoint {index}"
        north = check_number(source, item, "north", north)
        east = check_number(source, item, "east", east)
        lat, lon = frame.surface_point(north, east)
        entries.append((item, lat, lon, check_altitude(source, item, altitude)))
    return build_mission(source, home, "waypoints", entries, min_leg_m, cruise_speed_mps)
