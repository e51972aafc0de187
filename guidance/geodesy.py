"""The local frame of the missions: :mod:`aircraft.earth`'s, the same one the plant reports its
north/east in (one frame for the whole loop; see that module for the equations and errors)."""

from aircraft.earth import (WGS84_A_M, WGS84_F, LocalFrame, ecef_to_geodetic,  # noqa: F401
                            geodetic_to_ecef)

__all__ = ["WGS84_A_M", "WGS84_F", "LocalFrame", "ecef_to_geodetic", "geodetic_to_ecef"]
