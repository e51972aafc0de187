"""What the QP of one loop hands back and what it asks of a solver backend.

:class:`QPSolution` is one solve's result; :class:`QPBackend` the interface every backend
(:mod:`~smpc_autopilot.qp.piqp_`, :mod:`~smpc_autopilot.qp.daqp_`, a test double) implements
and :func:`~smpc_autopilot.qp.registry.register_backend` registers.
"""

from __future__ import annotations

from typing import NamedTuple, Protocol

import numpy as np

__all__ = ["QPSolution", "QPBackend", "UNCONSTRAINED_OPTIMAL"]


class QPSolution(NamedTuple):
    """One solve: ``v`` (the decision sequence), status text, success flag, iterations and
    the wall time of update + solve in s. A named tuple, as the autopilot's step records:
    one or more are built every control step."""

    v: np.ndarray
    status: str
    ok: bool
    iterations: int
    solve_time_s: float


#: The status text of a step served by the unconstrained optimum
#: (:mod:`~smpc_autopilot.qp.loop_qp`).
UNCONSTRAINED_OPTIMAL = "UNCONSTRAINED_OPTIMAL"


class QPBackend(Protocol):
    """What a :class:`~smpc_autopilot.qp.loop_qp.LoopQP` needs of a solver: built once from
    the LoopQP (``H``, ``G``, ``y_lo``, ``y_hi``), then ``solve(c, h)`` per step returning
    ``(y or None, status text, solved, iterations)``. Register one with
    :func:`~smpc_autopilot.qp.registry.register_backend`."""

    def solve(self, c: np.ndarray, h: np.ndarray) -> tuple: ...
