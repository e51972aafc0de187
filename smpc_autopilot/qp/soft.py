"""The exact-penalty soft QP of one loop, the hard QP's safety net.

:class:`SoftLoopQP` keeps the hard QP's rows (:mod:`~smpc_autopilot.qp.loop_qp`) with an l1
slack per relaxed row,

    min  0.5 y' H y + c' y + mu 1' sigma + 0.5 eps sigma' sigma
    s.t. [G_v G_t] y - E sigma <= rhs,  sigma >= 0,

an exact penalty (Kerrigan & Maciejowski, 2000): with mu above the largest multiplier of
the hard QP's rows, its solution is the hard QP's whenever that is feasible. The rows kept
hard (E has no column for them) are the first-step input rows, which ``v_0`` can always meet.
"""

from __future__ import annotations

import numpy as np

from .interface import QPSolution
from .loop_qp import LoopQP, QPData

__all__ = ["SoftLoopQP"]


class SoftLoopQP:
    """The exact-penalty soft QP of a loop (module docstring).

    Parameters
    ----------
    design : LoopDesign-like
        The hard QP's arrays and ``info["row_kinds"]``.
    penalty : float
        mu, in the hard QP's scaled cost units
        (:func:`~smpc_autopilot.qp.multiplier_bound.estimate_multiplier_bound`).
    backend : str
    hard_kinds : tuple of str
        Row kinds kept hard.
    """

    def __init__(self, design, penalty: float, backend: str = "piqp",
                 hard_kinds: tuple = ("first_step_input",)):
        kinds = np.array(design.info.get("row_kinds", ["state"] * design.G_v.shape[0]))
        soft_rows = np.flatnonzero(~np.isin(kinds, hard_kinds))
        rows, nv = design.G_v.shape
        ns = len(soft_rows)
        E = np.zeros((rows, ns))
        E[soft_rows, np.arange(ns)] = 1.0
        n = design.G_x.shape[1]
        S = np.zeros((n + nv + ns,) * 2)
        S[:n + nv, :n + nv] = design.S
        scale = float(np.max(np.abs(np.asarray(design.S)[n:, n:]))) or 1.0
        S[n + nv:, n + nv:] = 1e-6 * scale * np.eye(ns)
        c_const = np.concatenate([np.zeros(nv), np.full(ns, penalty * scale)])
        G_t = np.hstack([design.G_t, np.zeros((rows, ns))])
        self.data = QPData(S=S, G_v=np.hstack([design.G_v, -E]), G_t=G_t, G_x=design.G_x,
                           G_ax=design.G_ax, h=design.h, G_u=getattr(design, "G_u", None),
                           v_lo=np.concatenate([design.v_lo, np.zeros(ns)]),
                           v_hi=np.concatenate([design.v_hi, np.full(ns, 1e3)]),
                           c_const=c_const, abs_count=nv)
        self.nv = nv
        self.penalty = float(penalty)
        self.qp = LoopQP(self.data, backend)

    def solve(self, dx: np.ndarray, du_trim: np.ndarray | None = None) -> QPSolution:
        sol = self.qp.solve(dx, du_trim)
        return QPSolution(v=sol.v[:self.nv], status=sol.status, ok=sol.ok,
                          iterations=sol.iterations, solve_time_s=sol.solve_time_s)

    def slack(self, dx: np.ndarray, du_trim: np.ndarray | None = None) -> float:
        """Largest row violation of the soft solution at ``dx`` (0 where the hard QP is
        feasible, up to the solver's tolerance)."""
        sol = self.qp.solve(dx, du_trim)
        return float(np.max(sol.v[self.nv:], initial=0.0)) if sol.ok else float("inf")
