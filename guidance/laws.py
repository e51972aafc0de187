"""The lateral guidance laws a flight can use, behind one interface.

Every law turns the navigation state into the references the autopilot tracks,
``u_ref``, ``h_ref`` (in the :class:`guidance.waypoints.GuidanceReference` it returns) and
the bank reference ``phi_ref`` (left in its ``phi_ref_rad`` attribute), over the same
mission legs and waypoint sequence:

* ``paper``: the paper's waypoint guidance (:class:`guidance.waypoints.WaypointGuidance`:
  planned turns, lead turns, the CTE law with its no-correction zone, the 20 m proximity
  circle and finish line) and its heading PID (:class:`guidance.heading_loop.HeadingLoop`),
  which turns ``psi_ref`` into ``phi_ref``;
* ``l1``: ArduPlane's L1 (Park, Deyst & How 2004; :mod:`guidance.path_following.l1`);
* ``npfg``: PX4's NPFG (Stastny & Siegwart 2019; :mod:`guidance.path_following.npfg`);

the last two flown by :class:`guidance.path_following.PathFollowingGuidance`, which gives
``phi_ref = atan(a / g)`` within the heading loop's bank and bank-rate limits.
"""

from __future__ import annotations

from typing import Protocol

from guidance.heading_loop import HeadingLoop
from guidance.path_following import L1Law, NPFGLaw, PathFollowingGuidance
from guidance.settings import GuidanceSettings
from guidance.waypoints import GuidanceReference, ReachEvent, WaypointGuidance

__all__ = ["GUIDANCE_LAWS", "LateralGuidance", "PaperGuidance", "make_guidance"]

#: The laws, by the name ``--guidance`` and ``campaign.toml`` use.
GUIDANCE_LAWS: tuple[str, ...] = ("paper", "l1", "npfg")


class LateralGuidance(Protocol):
    """What the SIL loop flies: ``update`` once per guidance period, then ``phi_ref_rad``."""

    phi_ref_rad: float
    reach_events: list[ReachEvent]

    @property
    def done(self) -> bool: ...

    def update(self, nav) -> GuidanceReference: ...


class PaperGuidance:
    """The paper's waypoint guidance followed by its heading loop.

    ``update(nav)`` is ``WaypointGuidance.update(nav)``, then
    ``HeadingLoop.update(psi_ref, nav.heading_rad, turn_rate_ref, nav.airspeed_mps)``: the
    same calls, in the same order, as the SIL loop made before the laws could be chosen.

    Parameters
    ----------
    mission : Mission or sequence of (north_m, east_m, altitude_m)
        The waypoints.
    settings : GuidanceSettings, optional
        Parameters of both; the defaults when omitted.
    loop : bool, optional
        Repeat the mission.
    """

    def __init__(self, mission, settings: GuidanceSettings | None = None, *,
                 loop: bool = False) -> None:
        settings = settings if settings is not None else GuidanceSettings()
        self.waypoints = WaypointGuidance(mission, settings, loop=loop)
        self.heading_loop = HeadingLoop(settings)
        self.settings = settings
        self.phi_ref_rad = 0.0

    @property
    def reach_events(self) -> list[ReachEvent]:
        """Waypoints reached, in order."""
        return self.waypoints.reach_events

    @property
    def done(self) -> bool:
        """The mission is over."""
        return self.waypoints.done

    @property
    def points(self):
        """The mission's ``(north, east, altitude)`` points."""
        return self.waypoints.points

    @property
    def legs(self):
        """The mission's legs."""
        return self.waypoints.legs

    @property
    def lead_delays_s(self) -> dict[int, float]:
        """The lead turns' learnt delays (:attr:`WaypointGuidance.lead_delays_s`)."""
        return self.waypoints.lead_delays_s

    def update(self, nav) -> GuidanceReference:
        """One period of the guidance and of the heading loop."""
        ref = self.waypoints.update(nav)
        self.phi_ref_rad = self.heading_loop.update(ref.psi_ref_rad, nav.heading_rad,
                                                    ref.turn_rate_ref_radps,
                                                    getattr(nav, "airspeed_mps", None))
        return ref


def make_guidance(law: str, mission, settings: GuidanceSettings | None = None, *,
                  loop: bool = False) -> LateralGuidance:
    """The guidance of law ``law`` (one of :data:`GUIDANCE_LAWS`) over ``mission``.

    L1 takes ``settings.proximity_radius_m`` as ArduPlane's ``WP_RADIUS``; both
    path-following laws use their autopilot's default period and damping.

    Raises
    ------
    ValueError
        An unknown law, or a mission the guidance refuses.
    """
    settings = settings if settings is not None else GuidanceSettings()
    if law == "paper":
        return PaperGuidance(mission, settings, loop=loop)
    if law == "l1":
        return PathFollowingGuidance(mission, L1Law(waypoint_radius_m=settings.proximity_radius_m),
                                     settings, loop=loop)
    if law == "npfg":
        return PathFollowingGuidance(mission, NPFGLaw(), settings, loop=loop)
    raise ValueError(f"guidance law: expected one of {', '.join(GUIDANCE_LAWS)}, got {law!r}")
