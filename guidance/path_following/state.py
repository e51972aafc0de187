"""What the path-following laws read and what they give."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

__all__ = ["LateralCommand", "PathFollowingLaw", "VehicleState", "check_period_and_damping"]


@dataclass(frozen=True, slots=True)
class VehicleState:
    """The aircraft as the laws see it, in the local frame.

    Attributes
    ----------
    north_m, east_m : float
        Position, m.
    v_north_mps, v_east_mps : float
        Ground velocity, m/s.
    heading_rad : float
        Heading, rad clockwise from north (the direction of the air velocity).
    airspeed_mps : float
        True airspeed, m/s.
    wind_north_mps, wind_east_mps : float
        Wind estimate (where the air moves toward), m/s.
    """

    north_m: float
    east_m: float
    v_north_mps: float
    v_east_mps: float
    heading_rad: float
    airspeed_mps: float
    wind_north_mps: float = 0.0
    wind_east_mps: float = 0.0


@dataclass(frozen=True, slots=True)
class LateralCommand:
    """A law's output.

    Attributes
    ----------
    acceleration_mps2 : float
        Lateral acceleration demand, m/s^2, positive to the right.
    course_ref_rad : float
        The direction the law steers toward, rad clockwise from north: L1's line of sight,
        NPFG's air-velocity reference (a heading). Logged as the heading reference.
    feasibility : float
        NPFG's bearing feasibility in [0, 1]; 1 for L1.
    """

    acceleration_mps2: float
    course_ref_rad: float
    feasibility: float = 1.0


class PathFollowingLaw(Protocol):
    """A lateral law with its autopilot's waypoint acceptance (L1Law, NPFGLaw).

    Attributes
    ----------
    name : str
        The law's name in :data:`guidance.laws.GUIDANCE_LAWS`.
    finish_line : bool
        A waypoint also counts as reached once the aircraft is past the perpendicular to
        the leg through it.
    """

    name: str
    finish_line: bool

    def acceptance_radius_m(self, ground_speed_mps: float) -> float:
        """Distance from a waypoint inside which it is reached, m."""
        ...

    def command(self, path, state: VehicleState) -> LateralCommand:
        """The lateral acceleration demand on ``path`` (a LinePath or CirclePath)."""
        ...


def check_period_and_damping(settings) -> None:
    """The checks both laws' settings share: every field a finite number, ``period_s > 0``,
    ``0 < damping <= 1.5`` (raises :class:`~guidance.settings.SettingsError`)."""
    import dataclasses
    import math

    from guidance.settings import SettingsError

    for field in dataclasses.fields(settings):
        value = getattr(settings, field.name)
        if isinstance(value, bool) or not isinstance(value, int | float) or not (
                math.isfinite(value)):
            raise SettingsError(f"{field.name}: expected a finite number, got {value!r}")
    if not settings.period_s > 0:
        raise SettingsError(f"period_s: expected a value > 0, got {settings.period_s!r}")
    if not 0 < settings.damping <= 1.5:
        raise SettingsError(f"damping: expected 0 < value <= 1.5, got {settings.damping!r}")
