"""Waypoint guidance: mission files, local NED frame, waypoint logic, cross-track error."""
