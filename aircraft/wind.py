"""Wind of the campaigns: a fixed-direction steady wind of random intensity, plus Dryden
turbulence from JSBSim (Milspec, ``atmosphere/turb-type`` 3).

The paper: "fixed-direction wind turbulence ... modeled as random with uniform
distribution and maximum intensity of +-1 m/s".  The intensity is signed along a fixed
direction, so a negative draw blows the other way.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["WindSettings", "draw_wind_intensity_mps"]

TURBULENCE_TYPES = {"none": 0, "milspec": 3, "tustin": 4}


@dataclass(frozen=True)
class WindSettings:
    """Steady wind and turbulence for one flight.

    Attributes
    ----------
    toward_deg : float
        Direction the air moves toward, degrees clockwise from north.
    intensity_mps : float
        Signed steady wind speed along ``toward_deg`` [m/s].
    turbulence : str
        ``"none"``, ``"milspec"`` (Dryden, default when intensity > 0) or ``"tustin"``.
    turbulence_wind_20ft_mps : float
        Dryden low-altitude intensity parameter, the wind speed at 20 ft [m/s];
        the vertical gust standard deviation is 0.1 of it.
    turbulence_severity : int
        Milspec probability-of-exceedance index (1..7) for the high-altitude model.
    turbulence_seed : int
        JSBSim's random seed for the turbulence (``atmosphere/randomseed``).
    """

    toward_deg: float = 0.0
    intensity_mps: float = 0.0
    turbulence: str = "milspec"
    turbulence_wind_20ft_mps: float = 0.0
    turbulence_severity: int = 3
    turbulence_seed: int = 0

    def __post_init__(self) -> None:
        if not math.isfinite(self.toward_deg) or not math.isfinite(self.intensity_mps):
            raise ValueError("wind direction and intensity must be finite")
        if abs(self.intensity_mps) > 30.0:
            raise ValueError(f"wind intensity {self.intensity_mps} m/s is beyond 30 m/s")
        if self.turbulence not in TURBULENCE_TYPES:
            raise ValueError(f"turbulence must be one of {tuple(TURBULENCE_TYPES)}")
        if not 0.0 <= self.turbulence_wind_20ft_mps <= 30.0:
            raise ValueError("turbulence_wind_20ft_mps must be in [0, 30]")
        if not 1 <= self.turbulence_severity <= 7:
            raise ValueError("turbulence_severity must be in 1..7")
        if not 0 <= self.turbulence_seed < 2**31:
            raise ValueError("turbulence_seed must be in [0, 2**31)")

    @property
    def north_mps(self) -> float:
        return self.intensity_mps * math.cos(math.radians(self.toward_deg))

    @property
    def east_mps(self) -> float:
        return self.intensity_mps * math.sin(math.radians(self.toward_deg))

    @property
    def turbulence_on(self) -> bool:
        return self.turbulence != "none" and self.turbulence_wind_20ft_mps > 0.0


def draw_wind_intensity_mps(rng: np.random.Generator, max_intensity_mps: float) -> float:
    """Uniform in ``[-max, +max]``, the paper's wind draw."""
    if not max_intensity_mps >= 0.0:
        raise ValueError("max_intensity_mps must be >= 0")
    return float(rng.uniform(-max_intensity_mps, max_intensity_mps))
