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

from aircraft.properties import FT_PER_M, M_PER_FT

__all__ = ["WindSettings", "draw_wind_intensity_mps", "dryden_lateral_gust", "dryden_lateral_psd",
           "track_hold_heading_wander_radps"]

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


def dryden_lateral_gust(altitude_agl_m: float, wind_20ft_mps: float) -> tuple[float, float]:
    """Standard deviation [m/s] and scale length [m] of the Dryden lateral gust ``v_g`` below
    1000 ft, MIL-F-8785C as JSBSim's Milspec model takes them (h in ft):
    ``sigma_v = 0.1 W20 / (0.177 + 0.000823 h)^0.4``, ``L_v = h / (0.177 + 0.000823 h)^1.2``.
    """
    h_ft = altitude_agl_m * FT_PER_M
    if not 0.0 < h_ft <= 1000.0:
        raise ValueError(f"altitude {altitude_agl_m} m AGL is outside the low-altitude "
                         "model's (0, 1000 ft]")
    base = 0.177 + 0.000823 * h_ft
    return 0.1 * wind_20ft_mps / base**0.4, h_ft / base**1.2 * M_PER_FT


def dryden_lateral_psd(omega_radps, sigma_mps: float, scale_m: float, airspeed_mps: float):
    """One-sided Dryden spectrum of ``v_g`` in time, (m/s)^2 per rad/s, over ``omega >= 0``:
    ``Phi(w) = sigma^2 L / (pi V) (1 + 3 (L w / V)^2) / (1 + (L w / V)^2)^2``
    (``integral_0^inf Phi = sigma^2``)."""
    x = scale_m * np.asarray(omega_radps, float) / airspeed_mps
    return sigma_mps**2 * scale_m / (np.pi * airspeed_mps) * (1 + 3 * x**2) / (1 + x**2) ** 2


def track_hold_heading_wander_radps(airspeed_mps: float, altitude_agl_m: float,
                                    wind_20ft_mps: float, window_s: float = 1.0) -> float:
    """Heading change per second that a side gust forces on an aircraft that holds its
    ground track exactly, rad/s: the mean ``|diff|`` of consecutive ``window_s`` means of its
    crab angle ``v_g / V`` (small angles), divided by ``window_s``, for the Gaussian Dryden
    gust of :func:`dryden_lateral_gust`:

        E|d| = sqrt(2 / pi) std(d),  var(d) = integral_0^inf Phi(w) |1 - e^{-j w T}|^2
                                               sinc^2(w T / 2) dw / V^2

    (``T = window_s``; ``sinc(x) = sin(x) / x`` is the window mean's gain). A yardstick, not
    a bound: an aircraft that lets the gust move it off the line turns less.
    """
    from scipy.integrate import quad

    if wind_20ft_mps == 0.0:
        return 0.0
    sigma, scale = dryden_lateral_gust(altitude_agl_m, wind_20ft_mps)
    t = window_s

    def integrand(w):
        mean_gain = np.sinc(w * t / (2.0 * np.pi)) ** 2  # numpy's sinc is sin(pi x)/(pi x)
        return dryden_lateral_psd(w, sigma, scale, airspeed_mps) * mean_gain * (
            2.0 - 2.0 * np.cos(w * t))

    # the integrand decays as w^-4; its lobes end by ~100 / T
    var = quad(integrand, 0.0, 200.0 / t, limit=400)[0]
    return math.sqrt(2.0 / math.pi) * math.sqrt(var) / airspeed_mps / t
