"""Closed-loop checks of a loop design on its own linear models (no JSBSim).

The plant is the design's uncertain linear model with q drawn i.i.d. per step (the theory's
assumption) or held constant per run (physical), and w uniform in the noise box:

    dx_{k+1} = A(q_k) dx_k + B(q_k) du_k + w_k,   du_k = sat(u_trim + K dx_k + v*_0) - u_trim.

Reported per state: the empirical frequency of |dx_k| > box_k with a Clopper-Pearson
confidence interval, and the number of steps whose QP was infeasible (recursive feasibility).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.stats import beta as beta_dist

from .autopilot import LoopController
from .uncertainty import hat_weights

__all__ = ["ClosedLoopResult", "simulate_loop", "clopper_pearson"]


def clopper_pearson(k: int, n: int, confidence: float = 0.99) -> tuple[float, float]:
    """Two-sided exact binomial confidence interval of k successes in n trials."""
    a = 1.0 - confidence
    lo = 0.0 if k == 0 else float(beta_dist.ppf(a / 2, k, n - k + 1))
    hi = 1.0 if k == n else float(beta_dist.ppf(1 - a / 2, k + 1, n - k))
    return lo, hi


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
        lines = [f"steps {self.steps}, infeasible QPs {self.infeasible_steps}"]
        for k, name in enumerate(states):
            lo, hi = self.violation_ci[k]
            lines.append(f"  {name:>6}: violation {self.violation_rate[k]:.4f} "
                         f"(99% CI [{lo:.4f}, {hi:.4f}]) vs epsilon {epsilon}")
        return "\n".join(lines)


def simulate_loop(loop, steps: int, rng: np.random.Generator, noise: np.ndarray,
                  dx0: np.ndarray | None = None, q_per_step: bool = True,
                  backend: str = "daqp", fraction_g: int | None = None,
                  soft_fallback: bool = False) -> ClosedLoopResult:
    """Run the loop's controller on its uncertain linear model; see the module docstring.

    ``noise`` is the half-width of the uniform w (the design's ``info["noise_halfwidth_used"]``).
    """
    ctl = LoopController(loop, backend, soft_fallback=soft_fallback)
    n = loop.n
    G = loop.A_grid.shape[0]
    g = fraction_g or int(round(G ** (1.0 / 3.0)))
    Ag = loop.A_grid.reshape(G, -1)
    Bg = loop.B_grid.reshape(G, -1)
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
        lam = hat_weights(s[None, :], g)[0]
        A = (lam @ Ag).reshape(n, n)
        B = (lam @ Bg).reshape(n, loop.m)
        w = rng.uniform(-1.0, 1.0, n) * noise
        dx = A @ dx + B @ (u - loop.u_trim) + w
        viol += (np.abs(dx) > loop.state_box).astype(int)
    rate = viol / steps
    ci = np.array([clopper_pearson(int(v), steps) for v in viol])
    return ClosedLoopResult(steps=steps, infeasible_steps=infeasible, violations=viol,
                            violation_rate=rate, violation_ci=ci, solve_times_s=times,
                            dx_history=hist)
