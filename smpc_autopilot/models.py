"""What the offline design needs of the aircraft: a provider of linear models.

:func:`smpc_autopilot.design.design_smpc` and
:func:`smpc_autopilot.uncertainty.build_uncertain_models` call
``provider(mass_scale=, speed_scale=, inertia_scale=, dt_s=)`` over the uncertainty grid;
the default is ``aircraft.linear_models.linearize``
(:func:`smpc_autopilot.design.default_models_provider`), the tests' a synthetic flying wing. A provider may carry a ``fingerprint`` string (the
design cache then keys on it instead of hashing the models it returns).
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np

__all__ = ["DiscreteModel", "LoopModels", "ModelProvider"]


class DiscreteModel(Protocol):
    """One loop's discrete deviation model ``x+ = A x + B u`` about ``(x_trim, u_trim)``."""

    A: np.ndarray
    B: np.ndarray
    dt_s: float
    states: tuple
    inputs: tuple
    x_trim: np.ndarray
    u_trim: np.ndarray


class LoopModels(Protocol):
    """Both loops' models at one grid point."""

    longitudinal: DiscreteModel
    lateral: DiscreteModel


@runtime_checkable
class ModelProvider(Protocol):
    """``provider(mass_scale=1, speed_scale=1, inertia_scale=1, dt_s=0.1)`` -> the loops'
    models at those scales (factors on the nominal mass, cruise speed and inertia)."""

    def __call__(self, mass_scale: float = 1.0, speed_scale: float = 1.0,
                 inertia_scale: float = 1.0, dt_s: float = 0.1) -> LoopModels: ...
