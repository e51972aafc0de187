"""The DAQP backend of the loop QP: DAQP's dual active-set solver, warm-started from its
previous working set (:class:`DaqpBackend`); the oracle piqp is checked against.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from .loop_qp import LoopQP

__all__ = ["DaqpBackend"]


class DaqpBackend:
    """DAQP set up once from the lifted QP (bounds first, then the rows), updated with c and
    the rows' right-hand side per solve."""

    def __init__(self, qp: LoopQP):
        import daqp

        self.model = daqp.Model()
        self.qp = qp
        self._first = True
        ny = qp.H.shape[0]
        self._ny = ny
        self._blower_rows = np.full(qp.G.shape[0], -1e30)
        self.blower = np.concatenate([qp.y_lo, self._blower_rows])
        self.sense = np.zeros(ny + qp.G.shape[0], dtype=np.int32)

    def solve(self, c, h):
        qp = self.qp
        bupper = np.concatenate([qp.y_hi, h])
        if self._first:
            self.model.setup(qp.H, c.copy(), qp.G, bupper, self.blower, self.sense)
            self.model.settings = {"primal_tol": 1e-9, "iter_limit": 2000}
            self._first = False
        else:
            self.model.update(f=c.copy(), bupper=bupper)
        x, _fval, flag, info = self.model.solve()
        ok = flag in (1, 2)  # 1 optimal, 2 soft-optimal
        names = {1: "SOLVED", 2: "SOFT_OPTIMAL", -1: "INFEASIBLE", -2: "CYCLING",
                 -3: "UNBOUNDED", -4: "ITERLIMIT", -5: "NONCONVEX", -6: "OVERDETERMINED"}
        return (np.array(x) if ok else None), names.get(int(flag), f"FLAG_{flag}"), ok, \
            int(info.get("iterations", 0))
