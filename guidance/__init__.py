"""Waypoint guidance: mission files, local NED frame, waypoint logic, cross-track error, and
the lateral laws a flight can use (the paper's, L1, NPFG)."""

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
from guidance.laws import GUIDANCE_LAWS, LateralGuidance, PaperGuidance, make_guidance
from guidance.path_following import PathFollowingGuidance, WaypointUnreachable

__all__ = ["GUIDANCE_LAWS", "GuidanceReference", "GuidanceSettings", "HeadingLoop", "Leg",
           "LateralGuidance", "LocalFrame", "Mission", "MissionFileError", "NavState",
           "PaperGuidance", "Phase", "ReachEvent", "PathFollowingGuidance", "ReferenceSmoother", "SettingsError",
           "Waypoint", "WaypointGuidance", "WaypointUnreachable", "cross_track_error",
           "load_mission", "make_guidance", "mission_from_local", "read_plan", "read_wpl",
           "write_plan"]
