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

from guidance.mission_files.items import mission_from_items, mission_from_local
from guidance.mission_files.loading import load_mission
from guidance.mission_files.mission import (MAX_RANGE_M, NAV_WAYPOINT, Mission,
                                            MissionFileError, Waypoint)
from guidance.mission_files.qgc_plan import plan_document, read_plan, write_plan
from guidance.mission_files.qgc_wpl import WPL_HEADER, read_wpl

__all__ = ["MAX_RANGE_M", "NAV_WAYPOINT", "WPL_HEADER", "Mission", "MissionFileError",
           "Waypoint", "load_mission", "mission_from_items", "mission_from_local",
           "plan_document", "read_plan", "read_wpl", "write_plan"]
