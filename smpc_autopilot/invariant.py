"""The maximal robust positively invariant set of the terminal controller u = K dx.

For the polytopic closed loop ``dx+ = A_cl,g dx + w`` (every grid model g, whose convex hull
holds every A(q) of the box, so q may change at every step) and the noise box
``W = {|w| <= d}``, the maximal robust positively invariant set inside the polytope
``X = {H x <= h}`` (Kolmanovsky & Gilbert, 1998) is the limit of

.. math::

    O_0 = X, \\qquad
    O_{k+1} = O_k \\cap \\bigcap_g \\{x : H_j A_{cl,g} x \\le h_j - |H_j| d
    \\ \\ \\forall (H_j, h_j) \\in O_k\\},

and the iteration stops when a step adds no row that the set does not already imply (then
``O_k`` is invariant: every successor of every point stays in it for every g and w). Only the
rows added at the previous step need propagating. The rows are kept irredundant with HiGHS
LPs (:func:`~smpc_autopilot.reduction.remove_redundant`), in box-scaled coordinates.

The SMPC uses it as the target of the first-step constraint D_R and builds ``X`` from the
QP's own rows at v = 0: then at every dx in the set, v = 0 satisfies all the QP's rows
(the state, input and terminal rows by ``O <= X``, D_R by invariance), so a QP feasible at
one step is feasible at the next: recursive feasibility, certified by construction.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import linprog

__all__ = ["InvariantSet", "GainSearchSettings", "maximal_rpi", "minimal_rpi_extent",
           "rpi_reach_over_box", "search_rpi_gain", "switching_maximal_rpi",
           "terminal_rpi_obstruction"]


@dataclass(frozen=True)
class InvariantSet:
    """``{x : H x <= h}`` and how it was found.

    Attributes
    ----------
    H, h : ndarray
    converged : bool
        True if the iteration stopped on invariance (False: ``max_steps`` reached or the
        set became empty).
    steps : int
    empty : bool
    """

    H: np.ndarray
    h: np.ndarray
    converged: bool
    steps: int
    empty: bool

    def contains(self, x: np.ndarray, tol: float = 1e-9) -> bool:
        return bool(np.all(self.H @ x <= self.h + tol))


def _implied(H: np.ndarray, h: np.ndarray, row: np.ndarray, rhs: float, bounds, tol: float
             ) -> bool:
    res = linprog(-row, A_ub=H, b_ub=h, bounds=bounds, method="highs")
    if res.status == 2:         # the set itself is empty
        return True
    if res.status != 0:
        return False
    return -res.fun <= rhs + tol


def _irredundant(H: np.ndarray, h: np.ndarray, bounds, tol: float,
                 candidates: np.ndarray | None = None) -> np.ndarray:
    """Indices of rows not implied by the others (one LP per candidate row, in order; rows
    that are not candidates are kept)."""
    keep = np.ones(len(h), bool)
    for i in (range(len(h)) if candidates is None else candidates):
        others = keep.copy()
        others[i] = False
        if others.any() and _implied(H[others], h[others], H[i], h[i], bounds, tol):
            keep[i] = False
    return np.flatnonzero(keep)


def _bounding_box(H: np.ndarray, h: np.ndarray, bounds) -> tuple[np.ndarray, np.ndarray]:
    n = H.shape[1]
    lo, hi = np.empty(n), np.empty(n)
    for k in range(n):
        e = np.zeros(n)
        e[k] = 1.0
        lo[k] = linprog(e, A_ub=H, b_ub=h, bounds=bounds, method="highs").fun
        hi[k] = -linprog(-e, A_ub=H, b_ub=h, bounds=bounds, method="highs").fun
    return lo, hi


def maximal_rpi(Acl_grid: np.ndarray, H: np.ndarray, h: np.ndarray, noise: np.ndarray,
                scale: np.ndarray, max_steps: int = 200, tol: float = 1e-7) -> InvariantSet:
    """The maximal RPI set inside ``{H x <= h}`` (module docstring).

    Parameters
    ----------
    Acl_grid : ndarray (G, n, n)
        Closed-loop grid models A_g + B_g K.
    H, h : ndarray
        The constraint polytope X (bounded, containing the origin).
    noise : ndarray (n,)
        Half-widths d of W.
    scale : ndarray (n,)
        Positive state scales (the state box): the LPs are solved in x / scale.
    max_steps : int
        Give up (``converged = False``) after this many steps.
    """
    S = np.diag(scale)
    Acl_s = np.array([np.linalg.solve(S, a) @ S for a in Acl_grid])   # scaled models
    Hs = np.asarray(H, float) @ S
    hs = np.asarray(h, float).copy()
    ds = np.asarray(noise, float) / scale
    n = Hs.shape[1]
    bounds = [(-1e3, 1e3)] * n
    keep = _irredundant(Hs, hs, bounds, tol)
    Hs, hs = Hs[keep], hs[keep]
    newest = np.arange(len(hs))
    empty = InvariantSet(np.zeros((0, n)), np.zeros(0), False, 0, True)
    for step in range(1, max_steps + 1):
        cand_H = np.concatenate([Hs[newest] @ a for a in Acl_s])
        cand_h = np.tile(hs[newest] - np.abs(Hs[newest]) @ ds, len(Acl_s))
        if np.any(cand_h < -tol):       # the noise alone leaves the set: empty
            return InvariantSet(empty.H, empty.h, False, step, True)
        lo, hi = _bounding_box(Hs, hs, bounds)
        if not (np.all(np.isfinite(lo)) and np.all(lo <= hi + tol)):
            return InvariantSet(empty.H, empty.h, False, step, True)
        c0, r0 = 0.5 * (lo + hi), 0.5 * (hi - lo)
        worst = cand_H @ c0 + np.abs(cand_H) @ r0         # max over the bounding box
        todo = np.flatnonzero(worst > cand_h + tol)
        added = [j for j in todo if not _implied(Hs, hs, cand_H[j], cand_h[j], bounds, tol)]
        if not added:
            return InvariantSet(Hs @ np.linalg.inv(S), hs, True, step, False)
        first_new = len(hs)
        Hs = np.vstack([Hs, cand_H[added]])
        hs = np.concatenate([hs, cand_h[added]])
        # drop the new rows the other new rows imply (old rows stay: harmless, rarely many)
        keep = _irredundant(Hs, hs, bounds, tol, candidates=np.arange(first_new, len(hs)))
        Hs, hs = Hs[keep], hs[keep]
        newest = np.flatnonzero(keep >= first_new)
        if step % 10 == 0:              # now and then, prune the old rows too
            was_new = np.zeros(len(hs), bool)
            was_new[newest] = True
            keep = _irredundant(Hs, hs, bounds, tol)
            Hs, hs = Hs[keep], hs[keep]
            newest = np.flatnonzero(was_new[keep])
        if len(newest) == 0:
            return InvariantSet(Hs @ np.linalg.inv(S), hs, True, step, False)
    return InvariantSet(Hs @ np.linalg.inv(S), hs, False, max_steps, False)


def minimal_rpi_extent(Acl: np.ndarray, noise: np.ndarray, tol: float = 1e-12,
                       max_terms: int = 100_000) -> np.ndarray:
    r"""Half-widths of the minimal RPI set of ``x+ = Acl x + w``, ``|w| <= d``, per state:

    .. math::

        r_i = \sum_{k \ge 0} |e_i' A_{cl}^k|\, d,

    the support function of ``F = W + A W + A^2 W + ...`` (Kolmanovsky & Gilbert, 1998) in
    the direction of each state. Every RPI set of the system contains F, so a box
    ``|x_i| <= b_i`` with ``b_i < r_i`` holds none. ``inf`` where the series does not
    converge (``rho(Acl) >= 1``)."""
    Acl = np.asarray(Acl, float)
    d = np.asarray(noise, float)
    if np.max(np.abs(np.linalg.eigvals(Acl))) >= 1.0:
        return np.full(len(d), np.inf)
    r = np.zeros(len(d))
    P = np.eye(len(d))
    for _ in range(max_terms):
        term = np.abs(P) @ d
        r += term
        if np.max(term) <= tol * max(1.0, float(np.max(r))):
            break
        P = Acl @ P
    return r


def terminal_rpi_obstruction(loop) -> dict:
    """Why no terminal set robustly invariant under the loop's K fits its state box: per
    state, the largest minimal-RPI half-width over the grid models (each model held fixed:
    a set invariant under switching is invariant for each model, so it contains each
    model's minimal RPI set) over the box half-width. A ratio above 1 proves that no such
    set exists inside the box; ``possible`` says whether every ratio is at most 1."""
    K = np.asarray(loop.K, float)
    noise = np.asarray(loop.info["noise_halfwidth_used"], float)
    box = np.asarray(loop.state_box, float)
    extent = np.max([minimal_rpi_extent(a + b @ K, noise)
                     for a, b in zip(loop.A_grid, loop.B_grid)], axis=0)
    ratio = extent / box
    return {"minimal_rpi_over_box": dict(zip(loop.states, (float(v) for v in ratio))),
            "possible": bool(np.all(ratio <= 1.0))}


#: Closed loops with a spectral radius above this count as not contained (their minimal RPI
#: set is huge or unbounded); :func:`rpi_reach_over_box` stops its series after
#: ``_REACH_TERMS`` terms (0.995^400 = 0.13: a lower bound of the reach, tight well below).
_REACH_RHO = 0.995
_REACH_TERMS = 400


def rpi_reach_over_box(K, A_grid, B_grid, noise, box, input_margin) -> float:
    """How far ``u = K dx`` is from holding the noise inside the box and the inputs inside
    their margins: the largest, over the grid models (each held fixed), of the minimal-RPI
    set's half-width over the box half-width per state (:func:`minimal_rpi_extent`) and of
    the input's reach over that set over its margin per input,

    .. math::

        \\max_g \\sum_{k \\ge 0} |e_j' K A_{cl,g}^k|\\, d \\,/\\, m_j

    (the support of ``K F`` in each input's direction). Every RPI set contains each model's
    minimal one, so at most 1 is necessary for any terminal set invariant under K inside the
    box and the input limits; ``inf`` when a closed loop's spectral radius is above 0.995.
    The series is cut after 400 terms (a lower bound, tight unless the spectral radius is
    near that cut)."""
    K = np.asarray(K, float)
    noise, box = np.asarray(noise, float), np.asarray(box, float)
    acl = np.asarray(A_grid, float) + np.asarray(B_grid, float) @ K    # (models, n, n)
    if np.max(np.abs(np.linalg.eigvals(acl))) > _REACH_RHO:
        return float("inf")
    # minimal_rpi_extent for every model at once, sum_k |Acl^k| d, and the inputs' reach
    power = np.broadcast_to(np.eye(len(noise)), acl.shape).copy()
    extents = np.zeros((len(acl), len(noise)))
    input_extents = np.zeros((len(acl), K.shape[0]))
    for _ in range(_REACH_TERMS):
        extents += np.abs(power) @ noise
        input_extents += np.abs(K @ power) @ noise
        power = acl @ power
    return float(max(np.max(extents / box),
                     np.max(input_extents / np.asarray(input_margin, float))))


@dataclass(frozen=True)
class GainSearchSettings:
    """How :func:`search_rpi_gain` searches.

    Attributes
    ----------
    restarts : int
        Random restarts after the one from the given gain.
    seed : int
        Of the restarts' perturbations.
    max_iterations : int
        Nelder-Mead iterations per start.
    """

    restarts: int = 10
    seed: int = 0
    max_iterations: int = 1500


def search_rpi_gain(K0, A_grid, B_grid, noise, box, input_margin,
                    search: GainSearchSettings = GainSearchSettings()
                    ) -> tuple[np.ndarray, float]:
    """The gain with the smallest :func:`rpi_reach_over_box` found by Nelder-Mead from
    ``K0`` and from ``search.restarts`` random perturbations of the best so far (each gain
    times ``1 + 0.7 N(0, 1)``, seeded by ``search.seed``), each at most
    ``search.max_iterations`` long: ``(K, reach)``. A local search: a reach above 1 says no
    gain was found, not that none exists."""
    from scipy.optimize import minimize

    K0 = np.asarray(K0, float)
    rng = np.random.default_rng(search.seed)

    def reach(k):
        value = rpi_reach_over_box(k.reshape(K0.shape), A_grid, B_grid, noise, box,
                                   input_margin)
        return value if np.isfinite(value) else 1e3

    best_k, best = K0.ravel(), reach(K0.ravel())
    for trial in range(search.restarts + 1):
        start = best_k * (1.0 + 0.7 * rng.standard_normal(best_k.size)) if trial else best_k
        result = minimize(reach, start, method="Nelder-Mead",
                          options={"maxiter": search.max_iterations, "xatol": 1e-5,
                                   "fatol": 1e-5})
        if result.fun < best:
            best_k, best = result.x, float(result.fun)
    return best_k.reshape(K0.shape), best


def switching_maximal_rpi(loop, K, box, max_steps: int = 50) -> InvariantSet:
    """The maximal RPI set of ``u = K dx`` under the loop's grid models switching at every
    step and its design noise, inside the state box ``|dx| <= box`` and the input limits
    ``u_min - u_trim <= K dx <= u_max - u_trim`` (:func:`maximal_rpi`). ``loop`` is a
    :class:`~smpc_autopilot.loop_design.LoopDesign` (``A_grid, B_grid, u_min, u_max, u_trim`` and
    ``info["noise_halfwidth_used"]``); ``box`` may differ from its own (how large a box a
    gain could certify)."""
    K = np.asarray(K, float)
    box = np.asarray(box, float)
    n = len(box)
    H = np.vstack([np.eye(n), -np.eye(n), K, -K])
    h = np.concatenate([box, box, loop.u_max - loop.u_trim, loop.u_trim - loop.u_min])
    acl = np.asarray(loop.A_grid, float) + np.asarray(loop.B_grid, float) @ K
    return maximal_rpi(acl, H, h, np.asarray(loop.info["noise_halfwidth_used"], float), box,
                       max_steps=max_steps)
