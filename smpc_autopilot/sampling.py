"""Sample complexity of the sampled chance constraints and the draws of q and w.

Statistical-learning bound (Lorenzen et al., via Mammarella et al. TCST 2018):

    Ntilde(zeta, eps, delta) = ceil( 4.1/eps * ( ln(21.64/delta) + 4.39 zeta log2(8 e / eps) ) ),

with zeta = T m the number of decision variables (30 for the longitudinal loop, 15 lateral):
Ntilde(30, 0.05, 1e-3) = 95,472 and Ntilde(15, 0.05, 1e-3) = 48,145.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["sample_count", "UncertaintySamples", "draw_samples"]


def sample_count(zeta: int, epsilon: float, delta: float) -> int:
    """Ntilde(zeta, epsilon, delta); see the module docstring."""
    if zeta < 1:
        raise ValueError("zeta must be >= 1")
    if not (0.0 < epsilon < 1.0 and 0.0 < delta < 1.0):
        raise ValueError("epsilon and delta must lie in (0, 1)")
    val = 4.1 / epsilon * (math.log(21.64 / delta) + 4.39 * zeta * math.log2(8.0 * math.e / epsilon))
    return int(math.ceil(val - 1e-9))


@dataclass(frozen=True)
class UncertaintySamples:
    """N i.i.d. sequences over the horizon.

    Attributes
    ----------
    s : ndarray (N, T, 3)
        Normalized parameters (mass, speed, inertia) per step, uniform on [-1, 1]^3.
    w : ndarray (N, T, n)
        Additive noise per step, uniform on the box [-d, d].
    """

    s: np.ndarray
    w: np.ndarray

    @property
    def count(self) -> int:
        return self.s.shape[0]


def draw_samples(rng: np.random.Generator, count: int, horizon: int,
                 noise_halfwidth: np.ndarray) -> UncertaintySamples:
    """Draw q (i.i.d. per step, as the theory assumes) and w uniformly."""
    d = np.asarray(noise_halfwidth, float)
    s = rng.uniform(-1.0, 1.0, size=(count, horizon, 3))
    w = rng.uniform(-1.0, 1.0, size=(count, horizon, d.size)) * d
    return UncertaintySamples(s=s, w=w)
