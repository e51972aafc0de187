"""Waypoint guidance: mission files, local NED frame, waypoint logic, cross-track error."""

from guidance.cross_track import Leg, cross_track_error
from guidance.geodesy import LocalFrame
from guidance.heading_loop import HeadingLoop
from guidance.mission_files import (
                                    Mission,
                                    MissionFileError,
                                    Waypoint,
                                    load_mission,
                                    mission_from_local,
                                    read_plan,
                                    read_wpl,
                                    write_plan,
)
from guidance.settings import GuidanceSettings, SettingsError
from guidance.smoother import ReferenceSmoother
from guidance.waypoints import GuidanceReference, NavState, Phase, ReachEvent, WaypointGuidance

__all__ = ["GuidanceReference", "GuidanceSettings", "HeadingLoop", "Leg", "LocalFrame",
           "Mission", "MissionFileError", "NavState", "Phase", "ReachEvent",
           "ReferenceSmoother", "SettingsError", "Waypoint", "WaypointGuidance",
           "cross_track_error", "load_mission", "mission_from_local", "read_plan", "read_wpl",
           "write_plan"]
