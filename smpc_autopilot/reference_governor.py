"""The scalar reference governor of the online step.

:func:`govern` is the scalar reference governor (Bemporad, IEEE TAC 1998; Garone, Di Cairano
& Kolmanovsky, Automatica 2017): between a reference ``r_0`` the QP can reach and the wanted one
``r_1``, take ``r_0 + kappa (r_1 - r_0)`` with the largest
``kappa in [0, 1]`` for which the hard QP is feasible (kappa = 1 first, then 0, then a
bisection), so that the QP is only given references it can reach. The autopilot's
``r_0`` is the measured state (dx = 0) and ``r_1`` the reference trajectory
(:meth:`smpc_autopilot.autopilot.LoopController.track`).
"""

from __future__ import annotations

from typing import Callable, TypeVar

__all__ = ["govern"]

S = TypeVar("S")


def govern(solve_at: Callable[[float], S | None], bisections: int = 3
           ) -> tuple[float, S | None]:
    """Largest admissible ``kappa`` and its solution (module docstring).

    Parameters
    ----------
    solve_at : callable
        ``solve_at(kappa)`` returns the QP solution for the reference
        ``r_0 + kappa (r_1 - r_0)``, or None if the hard QP is infeasible there.
    bisections : int
        Solves spent refining kappa in (0, 1) once kappa = 0 is feasible and 1 is not.

    Returns
    -------
    (kappa, solution)
        ``(1, s)`` when the wanted reference is admissible; ``(kappa, s)`` with the best
        admissible ``kappa`` found; ``(0, None)`` when not even ``r_0`` is (then the caller
        relaxes the constraints).
    """
    sol = solve_at(1.0)
    if sol is not None:
        return 1.0, sol
    best = solve_at(0.0)
    if best is None:
        return 0.0, None
    lo, hi, kappa = 0.0, 1.0, 0.0
    for _ in range(bisections):
        mid = 0.5 * (lo + hi)
        s = solve_at(mid)
        if s is not None:
            lo, kappa, best = mid, mid, s
        else:
            hi = mid
    return kappa, best
