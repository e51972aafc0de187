"""Check the linear models against the nonlinear JSBSim response to small doublets.

The doublet holds ``+amplitude`` for ``half_period_s``, then ``-amplitude`` for as long,
then trim, on top of the trim command; the nonlinear plant steps at 0.01 s, the discrete
model at its own ``dt_s`` with the same (piecewise-constant) input.  The error of a state is

.. math::

    e_i = \\frac{\\max_k |x^{nl}_{i,k} - x^{lin}_{i,k}|}{\\max_k |x^{nl}_{i,k} - x_{i,trim}|},

the worst miss relative to the largest excursion the nonlinear model makes.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .linear_models import LinearModels, linearize
from .plant import Command, Plant, PlantSettings

__all__ = ["DoubletComparison", "compare_doublet"]


@dataclass(frozen=True)
class DoubletComparison:
    loop: str
    states: tuple[str, ...]
    time_s: np.ndarray
    nonlinear: np.ndarray
    linear: np.ndarray
    relative_error: dict[str, float]


def compare_doublet(loop: str = "longitudinal", amplitude: float = 0.02,
                    half_period_s: float = 0.5, duration_s: float = 3.0,
                    models: LinearModels | None = None) -> DoubletComparison:
    """Fly an elevator (``loop="longitudinal"``) or aileron (``"lateral"``) doublet."""
    if loop not in ("longitudinal", "lateral"):
        raise ValueError("loop must be 'longitudinal' or 'lateral'")
    models = models or linearize()
    linear_model = getattr(models, loop)
    plant = Plant(PlantSettings(airspeed_mps=models.trim.airspeed_mps,
                                altitude_m=models.trim.altitude_m))
    trim = plant.trim_command
    steps_per_sample = round(linear_model.dt_s / plant.dt_s)
    n_samples = round(duration_s / linear_model.dt_s)
    x_nl = np.empty((n_samples + 1, len(linear_model.states)))
    x_lin = np.empty_like(x_nl)
    x_nl[0] = getattr(plant.state, loop)
    x_lin[0] = linear_model.x_trim
    dx = np.zeros(len(linear_model.states))
    for k in range(n_samples):
        t = k * linear_model.dt_s
        value = amplitude if t < half_period_s else (-amplitude if t < 2 * half_period_s else 0.0)
        if loop == "longitudinal":
            command = Command(trim.throttle, trim.elevator + value, 0.0)
            du = np.array([0.0, value])
        else:
            command = Command(trim.throttle, trim.elevator, value)
            du = np.array([value])
        plant.run(command, steps_per_sample)
        x_nl[k + 1] = getattr(plant.state, loop)
        dx = linear_model.A @ dx + linear_model.B @ du
        x_lin[k + 1] = linear_model.x_trim + dx
    excursion = np.max(np.abs(x_nl - linear_model.x_trim), axis=0)
    miss = np.max(np.abs(x_nl - x_lin), axis=0)
    return DoubletComparison(
        loop=loop, states=linear_model.states,
        time_s=np.arange(n_samples + 1) * linear_model.dt_s,
        nonlinear=x_nl, linear=x_lin,
        relative_error={s: float(m / e) if e > 0 else 0.0
                        for s, m, e in zip(linear_model.states, miss, excursion)})
