"""Feasibility of a loop's online QP as the offline design checks it (linear programs).

:func:`qp_feasible` asks whether the QP's rows admit a v at one right-hand side;
:func:`feasible_share` is the share of random deviations at which they do;
:func:`certify_first_step_set` finds the first-step set C on which the QP is feasible at
every corner (hence everywhere in C), which certifies recursive feasibility.
"""

from __future__ import annotations

import numpy as np

__all__ = ["qp_feasible", "feasible_share", "FEASIBLE_SHARE_DRAWS", "box_corners",
           "certify_first_step_set"]


def qp_feasible(G_v, G_t, rhs, v_lo, v_hi) -> bool:
    """Whether ``G_v v + G_t t <= rhs``, ``|v| <= t``, ``v_lo <= v <= v_hi`` has a solution."""
    from scipy.optimize import linprog

    nv = G_v.shape[1]
    A = np.vstack([np.hstack([G_v, G_t]),
                   np.hstack([np.eye(nv), -np.eye(nv)]),
                   np.hstack([-np.eye(nv), -np.eye(nv)])])
    b = np.concatenate([rhs, np.zeros(2 * nv)])
    bounds = [(lo, hi) for lo, hi in zip(v_lo, v_hi)] + [(0, None)] * nv
    res = linprog(np.zeros(2 * nv), A_ub=A, b_ub=b, bounds=bounds, method="highs")
    return bool(res.status == 0)


#: Deviations drawn for :func:`feasible_share`.
FEASIBLE_SHARE_DRAWS = 200


def feasible_share(rows, v_lo, v_hi, box, fraction: float, rng: np.random.Generator,
                   draws: int = FEASIBLE_SHARE_DRAWS) -> float:
    """Share of dx drawn uniformly in ``fraction * box`` for which the QP is feasible (LP).

    ``rows`` holds the QP's rows ``G_v, G_t, G_x, G_ax, h`` (a
    :class:`~smpc_autopilot.constraint_rows.ConstraintSet` or a
    :class:`~smpc_autopilot.loop_design.LoopDesign`)."""
    G_v, G_t, G_x, G_ax, h = rows.G_v, rows.G_t, rows.G_x, rows.G_ax, rows.h
    ok = 0
    for _ in range(draws):
        dx = rng.uniform(-1.0, 1.0, len(box)) * fraction * box
        ok += qp_feasible(G_v, G_t, h - G_x @ dx - G_ax @ np.abs(dx), v_lo, v_hi)
    return ok / draws


def box_corners(half: np.ndarray):
    """The 2^n corners of the box ``|x| <= half`` (a generator)."""
    n = len(half)
    for k in range(2 ** n):
        signs = np.array([1.0 if (k >> i) & 1 else -1.0 for i in range(n)])
        yield signs * half


def certify_first_step_set(all_feasible, c_min: float, c_max: float, iters: int = 8
                           ) -> tuple[float, bool]:
    """Largest scale c in (c_min, c_max] (bisection) with the QP, including D_R into
    C = {|dx| <= c box}, feasible at every corner of C. The QP's feasible set of dx is convex,
    so then C lies inside it: every feasible step lands in C (D_R) where the QP is feasible
    again, which certifies recursive feasibility. Returns (c, certified)."""
    if all_feasible(c_max):
        return c_max, True
    lo, hi = c_min, c_max
    best = None
    for _ in range(iters):
        mid = 0.5 * (lo + hi)
        if mid > c_min and all_feasible(mid):
            best, lo = mid, mid
        else:
            hi = mid
    if best is None:
        return c_max, False
    return best, True
