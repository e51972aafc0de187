"""Path-following laws flown over the paper's waypoint missions: L1 (ArduPlane) and NPFG (PX4)."""

from guidance.path_following.follower import PathFollowingGuidance, WaypointUnreachable
from guidance.path_following.l1 import L1Law, L1Settings, l1_distance_m, l1_lateral_acceleration
from guidance.path_following.npfg import (NPFGLaw, NPFGSettings, bearing_feasibility,
                                          npfg_lateral_acceleration, track_error_bound_m)
from guidance.path_following.paths import CirclePath, LinePath, PathPoint
from guidance.path_following.state import LateralCommand, PathFollowingLaw, VehicleState

__all__ = ["CirclePath", "L1Law", "L1Settings", "LateralCommand", "LinePath", "NPFGLaw",
           "NPFGSettings", "PathFollowingGuidance", "PathFollowingLaw", "PathPoint", "VehicleState",
           "WaypointUnreachable", "bearing_feasibility", "l1_distance_m",
           "l1_lateral_acceleration", "npfg_lateral_acceleration", "track_error_bound_m"]
