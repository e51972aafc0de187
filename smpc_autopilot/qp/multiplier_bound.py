"""The exact penalty's lower bound: the largest multiplier of a hard loop QP's design rows
over seeded feasible deviations (:func:`estimate_multiplier_bound`), remembered per design.
"""

from __future__ import annotations

import weakref

import numpy as np

from .loop_qp import LoopQP

__all__ = ["estimate_multiplier_bound"]

#: :func:`estimate_multiplier_bound`'s results in this process, by (id of the design,
#: draws, box fraction, seed), each beside a weak reference to its design (an id is reused
#: once its object is gone; the reference tells).
_MULTIPLIER_BOUNDS: dict = {}


def estimate_multiplier_bound(design, draws: int = 64, box_fraction: float = 0.3,
                              seed: int = 0) -> float:
    """Largest multiplier of the hard QP's design rows (scaled cost units) over ``draws``
    feasible deviations drawn uniformly in ``box_fraction`` times the state box (seeded):
    the exact penalty must exceed it. Falls back to 1 when no draw is feasible.

    A function of the design and the arguments alone (its own QP, a seeded draw), so for an
    integer seed it is computed once per design object in a process: every run of a
    campaign builds its autopilot from the same design, and the 64 solves cost about 35 ms
    a loop. A design is not to be changed in place (its record is frozen; its arrays are
    taken as they were at the first call)."""
    if not isinstance(seed, (int, np.integer)):  # None, a Generator: a draw of its own
        return _estimate_multiplier_bound(design, draws, box_fraction, seed)
    key = (id(design), int(draws), float(box_fraction), int(seed))
    known = _MULTIPLIER_BOUNDS.get(key)
    if known is not None and known[0]() is design:
        return known[1]
    bound = _estimate_multiplier_bound(design, draws, box_fraction, seed)
    for stale in [k for k, (ref, _) in _MULTIPLIER_BOUNDS.items() if ref() is None]:
        del _MULTIPLIER_BOUNDS[stale]
    try:
        _MULTIPLIER_BOUNDS[key] = (weakref.ref(design), bound)
    except TypeError:  # an object without weak references (a test's plain namespace)
        pass
    return bound


def _estimate_multiplier_bound(design, draws: int, box_fraction: float, seed) -> float:
    qp = LoopQP(design, "piqp")
    rng = np.random.default_rng(seed)
    box = np.asarray(design.state_box, float)
    largest = 0.0
    for _ in range(draws):
        dx = rng.uniform(-1.0, 1.0, box.size) * box_fraction * box
        sol = qp.solve(dx)
        mult = qp.multipliers
        if sol.ok and mult is not None:
            largest = max(largest, float(np.max(mult[:qp.m_design], initial=0.0)))
    return largest if largest > 0 else 1.0
