"""A loop's design problem: its weights, limits, noise and design domain in deviation
coordinates, from the settings and the loop's trim (:func:`loop_problem`)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .settings import SMPCSettings
from .tightening import ConstraintSpec
from .uncertainty import UncertainModel

__all__ = ["loop_limits", "LoopProblem", "loop_problem"]


def loop_limits(settings: SMPCSettings, name: str):
    """(Q, R, state_box, noise, u_min, u_max) of a loop, absolute input limits."""
    if name == "longitudinal":
        return (np.diag(settings.q_long_diag), np.diag(settings.r_long_diag),
                np.array(settings.state_box_long_si), np.array(settings.noise_long_halfwidth_si),
                np.array([settings.throttle_min, -settings.elevator_limit]),
                np.array([settings.throttle_max, settings.elevator_limit]))
    return (np.diag(settings.q_lat_diag), np.diag(settings.r_lat_diag),
            np.array(settings.state_box_lat_si), np.array(settings.noise_lat_halfwidth_si),
            np.array([-settings.aileron_limit]), np.array([settings.aileron_limit]))


@dataclass(frozen=True)
class LoopProblem:
    """One loop's design problem in deviation coordinates (:func:`loop_problem`).

    Attributes
    ----------
    Q, R : ndarray
        Weights.
    box, noise : ndarray
        State-deviation box and the noise half-width (scaled by ``noise_scale``).
    u_min, u_max : ndarray
        Absolute input limits; ``u_lo``, ``u_hi`` the same about the trim.
    horizon_steps : int
    v_box : ndarray (T m,)
        Bound of |v| in the design domain.
    dx_domain : ndarray (n,)
        The deviations the QP is designed for.
    spec : ConstraintSpec
    """

    Q: np.ndarray
    R: np.ndarray
    box: np.ndarray
    noise: np.ndarray
    u_min: np.ndarray
    u_max: np.ndarray
    u_lo: np.ndarray
    u_hi: np.ndarray
    horizon_steps: int
    v_box: np.ndarray
    dx_domain: np.ndarray
    spec: ConstraintSpec

    @property
    def z_lo(self) -> np.ndarray:
        """Lower corner of the design domain of z = [dx; v]."""
        return np.concatenate([-self.dx_domain, -self.v_box])

    @property
    def z_hi(self) -> np.ndarray:
        return np.concatenate([self.dx_domain, self.v_box])


def loop_problem(model: UncertainModel, settings: SMPCSettings) -> LoopProblem:
    """The limits, weights and domain of ``model``'s loop; the trim input must lie strictly
    inside the input limits."""
    Q, R, box, noise, u_min, u_max = loop_limits(settings, model.name)
    noise = noise * settings.noise_scale
    u_lo, u_hi = u_min - model.u_trim, u_max - model.u_trim
    if np.any(u_lo >= 0) or np.any(u_hi <= 0):
        raise ValueError(f"{model.name}: trim input {model.u_trim} is not strictly inside the "
                         f"input limits [{u_min}, {u_max}]")
    T = settings.horizon_steps
    return LoopProblem(Q=Q, R=R, box=box, noise=noise, u_min=u_min, u_max=u_max, u_lo=u_lo,
                       u_hi=u_hi, horizon_steps=T,
                       v_box=np.tile(settings.v_box_fraction * (u_hi - u_lo), T),
                       dx_domain=settings.domain_box_factor * box,
                       spec=ConstraintSpec(state_box=box, u_lo=u_lo, u_hi=u_hi, noise=noise))
