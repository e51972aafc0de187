"""One loop's controller flown on its own uncertain linear model (no JSBSim).

The plant is the design's uncertain linear model with q drawn i.i.d. per step (the theory's
assumption) or held constant per run (physical), and w uniform in the noise box:

    dx_{k+1} = A(q_k) dx_k + B(q_k) du_k + w_k,   du_k = sat(u_trim + K dx_k + v*_0) - u_trim,

A(q), B(q) the design's interpolant of its grid models
(:func:`~smpc_autopilot.validation.linear_plant.model_at`). :func:`simulate_loop` flies one
long trajectory (:class:`ClosedLoopSettings`) and reports per state the empirical frequency
of |dx_k| > box_k with a Clopper-Pearson interval, and the number of steps whose QP was
infeasible (recursive feasibility).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..autopilot import LoopController
from .binomial import clopper_pearson
from .linear_plant import grid_points_per_axis, model_at

__all__ = ["ClosedLoopSettings", "ClosedLoopResult", "simulate_loop"]


@dataclass(frozen=True)
class ClosedLoopSettings:
    """One trajectory of :func:`simulate_loop`.

    Attributes
    ----------
    steps : int
        Closed-loop steps.
    noise : ndarray (n,)
        Half-width of the uniform w, SI (the design's ``info["noise_halfwidth_used"]``).
    dx0 : ndarray (n,), optional
        Start deviation; None: zero.
    q_per_step : bool
        True: q drawn i.i.d. at every step; False: drawn once and held.
    backend : str
        QP solver (:func:`smpc_autopilot.qp.available_backends`).
    grid_points : int, optional
        Grid points per uncertainty axis of the interpolant; None: the design's.
    soft_fallback : bool
        Whether the exact-penalty soft QP serves a step the hard QP fails.
    """

    steps: int
    noise: np.ndarray
    dx0: np.ndarray | None = None
    q_per_step: bool = True
    backend: str = "daqp"
    grid_points: int | None = None
    soft_fallback: bool = False


@dataclass(frozen=True)
class ClosedLoopResult:
    """Outcome of :func:`simulate_loop`.

    Attributes
    ----------
    steps : int
    infeasible_steps : int
        Steps whose QP was not solved (fallback applied).
    violations : ndarray (n,)
        Steps with |dx_k| > box_k, per state (k >= 1).
    violation_rate : ndarray (n,)
    violation_ci : ndarray (n, 2)
        99 % Clopper-Pearson interval of each rate.
    solve_times_s : ndarray
    dx_history : ndarray (steps, n)
        The deviation at which each QP was solved (a replayable QP sequence).
    """

    steps: int
    infeasible_steps: int
    violations: np.ndarray
    violation_rate: np.ndarray
    violation_ci: np.ndarray
    solve_times_s: np.ndarray
    dx_history: np.ndarray

    def report(self, states: tuple, epsilon: float) -> str:
        """Lines of text: the steps, infeasible QPs and each state's rate with its interval."""
        lines = [f"steps {self.steps}, infeasible QPs {self.infeasible_steps}"]
        for k, name in enumerate(states):
            lo, hi = self.violation_ci[k]
            lines.append(f"  {name:>6}: violation {self.violation_rate[k]:.4f} "
                         f"(99% CI [{lo:.4f}, {hi:.4f}]) vs epsilon {epsilon}")
        return "\n".join(lines)


def simulate_loop(loop, run: ClosedLoopSettings, rng: np.random.Generator) -> ClosedLoopResult:
    """Run the loop's controller on its uncertain linear model for ``run.steps`` steps
    (module docstring), q and w drawn from ``rng``."""
    steps, noise, dx0, q_per_step = run.steps, run.noise, run.dx0, run.q_per_step
    ctl = LoopController(loop, run.backend, soft_fallback=run.soft_fallback)
    n = loop.n
    g = run.grid_points or grid_points_per_axis(loop)
    dx = np.zeros(n) if dx0 is None else np.asarray(dx0, float).copy()
    r = loop.x_trim
    viol = np.zeros(n, dtype=int)
    infeasible = 0
    times = np.zeros(steps)
    hist = np.zeros((steps, n))
    s = rng.uniform(-1.0, 1.0, 3)
    for k in range(steps):
        hist[k] = dx
        u, rec = ctl.step(r + dx, r)
        infeasible += int(rec.fallback)
        times[k] = rec.solve_time_s
        if q_per_step:
            s = rng.uniform(-1.0, 1.0, 3)
        A, B = model_at(loop, s, g)
        w = rng.uniform(-1.0, 1.0, n) * noise
        dx = A @ dx + B @ (u - loop.u_trim) + w
        viol += (np.abs(dx) > loop.state_box).astype(int)
    rate = viol / steps
    ci = np.array([clopper_pearson(int(v), steps) for v in viol])
    return ClosedLoopResult(steps=steps, infeasible_steps=infeasible, violations=viol,
                            violation_rate=rate, violation_ci=ci, solve_times_s=times,
                            dx_history=hist)
