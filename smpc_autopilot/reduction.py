"""Reduction of sampled half-spaces  A z <= b  (z = [dx; v]) that never enlarges the set.

Two sound methods, compared in the design report:

* :func:`compress` (default): one row per (step, row, side). With the midrange normal
  a0 = (max_i a_i + min_i a_i)/2 and D = max_i |a_i - a0| (componentwise),

      a_i' z = a0' z + (a_i - a0)' z <= a0' z + D' |z|,

  so  a0' z + D_x' |dx| + D_v' |v| <= min_i b_i  implies every sampled row. The |dx| term is
  evaluated online (dx is measured); |v| is represented exactly in the QP by t >= v,
  t >= -v (D_v >= 0). Inner approximation, no bound on z needed.
  :func:`partition_cells` splits a group's samples into cells of similar normals (a
  principal-direction tree), and compressing each cell gives one row per cell: every sample
  lies in exactly one cell, so the rows still imply every sampled row (sound), and the
  interval hull of a cell is narrower (less conservative). One cell is the plain compression.
* :func:`remove_redundant` (``"exact"``): Clarkson's algorithm with ray shooting, HiGHS LPs,
  over a bounded domain lo <= z <= hi (the dx part of the domain is enforced online by
  treating a state outside it as infeasible). Inside the domain the kept rows define exactly
  the sampled set. Its cost grows with N times the number of non-redundant rows.

:func:`nonredundant_lower_bound` counts rows proved non-redundant by random ray shooting from
an interior point: a cheap lower bound of the exact method's count at the paper's sizes.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import linprog

__all__ = ["CompressedRow", "compress", "partition_cells", "trivially_redundant",
           "chebyshev_center",
           "remove_redundant", "nonredundant_lower_bound", "EmptySetError"]


class EmptySetError(RuntimeError):
    """The sampled set has no interior point in the domain."""


@dataclass(frozen=True)
class CompressedRow:
    """a' z + dabs_x' |dx| + dabs_v' |v| <= beta."""

    a: np.ndarray
    beta: float
    dabs_x: np.ndarray
    dabs_v: np.ndarray


def compress(A: np.ndarray, b: np.ndarray, n: int) -> CompressedRow:
    """One conservative row implying every row of A z <= b (module docstring)."""
    hi, lo = A.max(axis=0), A.min(axis=0)
    a0 = 0.5 * (hi + lo)
    D = 0.5 * (hi - lo)
    # exact zeros stay zeros (columns a group does not depend on)
    return CompressedRow(a=a0, beta=float(np.min(b)), dabs_x=D[:n].copy(), dabs_v=D[n:].copy())


def partition_cells(A: np.ndarray, scale: np.ndarray, cells: int) -> list[np.ndarray]:
    """Split the rows of ``A`` (normals, N x d) into at most ``cells`` index sets.

    In coordinates scaled by ``scale`` (the domain half-widths, so that a normal's spread is
    measured as the row change it causes over the domain), the cell of largest spread
    ``sum_k (max - min)_k`` is split at the median of its projection on its principal
    direction (power iteration from the row of largest norm, so deterministic), until there
    are ``cells`` cells. The compressed row of a cell (:func:`compress`) implies each of its
    rows, so the union of the cells' rows is an inner approximation of the sampled set.
    """
    As = np.asarray(A, float) * scale
    out = [np.arange(len(As))]
    spread = [float(np.ptp(As, axis=0).sum())] if len(As) else [0.0]
    while len(out) < cells:
        j = int(np.argmax(spread))
        idx = out[j]
        if len(idx) < 2 or spread[j] == 0.0:
            break
        sub = As[idx] - As[idx].mean(axis=0)
        v = sub[int(np.argmax(np.abs(sub).sum(axis=1)))].copy()
        for _ in range(20):
            v = sub.T @ (sub @ v)
            v /= np.linalg.norm(v) or 1.0
        proj = sub @ v
        lo = proj <= np.median(proj)
        if lo.all() or not lo.any():
            break
        out[j], spread[j] = idx[lo], float(np.ptp(As[idx[lo]], axis=0).sum())
        out.append(idx[~lo])
        spread.append(float(np.ptp(As[idx[~lo]], axis=0).sum()))
    return out


def trivially_redundant(A: np.ndarray, b: np.ndarray, lo: np.ndarray, hi: np.ndarray
                        ) -> np.ndarray:
    """Rows with max_{lo <= z <= hi} a' z <= b (satisfied on the whole domain box)."""
    worst = np.maximum(A * lo, A * hi).sum(axis=1)
    return worst <= b


def chebyshev_center(A: np.ndarray, b: np.ndarray, lo: np.ndarray, hi: np.ndarray
                     ) -> tuple[np.ndarray, float]:
    """Centre and radius of the largest ball in {A z <= b, lo <= z <= hi} (radius capped at 1
    in units of the domain half-widths: the LP is solved in box-normalized coordinates)."""
    d = A.shape[1]
    c0 = 0.5 * (lo + hi)
    s = 0.5 * (hi - lo)
    As = A * s                       # z = c0 + s * y, |y| <= 1
    bs = b - A @ c0
    norms = np.linalg.norm(As, axis=1)
    # variables [y, r]: max r  s.t. As y + r ||As_i|| <= bs, -1 + r <= y <= 1 - r
    G = np.vstack([np.hstack([As, norms[:, None]]),
                   np.hstack([np.eye(d), np.ones((d, 1))]),
                   np.hstack([-np.eye(d), np.ones((d, 1))])])
    h = np.concatenate([bs, np.ones(d), np.ones(d)])
    cost = np.zeros(d + 1)
    cost[-1] = -1.0
    res = linprog(cost, A_ub=G, b_ub=h, bounds=[(None, None)] * d + [(0.0, 1.0)], method="highs")
    if res.status != 0 or res.x[-1] <= 1e-9:
        raise EmptySetError("sampled set has no interior point in the domain")
    y = res.x[:d]
    return c0 + s * y, float(res.x[-1])


def _first_hit(A: np.ndarray, slack: np.ndarray, direction: np.ndarray) -> tuple[int, float]:
    den = A @ direction
    t = np.full(len(slack), np.inf)
    pos = den > 1e-14
    t[pos] = slack[pos] / den[pos]
    j = int(np.argmin(t))
    return j, float(t[j])


def remove_redundant(A: np.ndarray, b: np.ndarray, lo: np.ndarray, hi: np.ndarray,
                     tol: float = 1e-9, fixed: tuple[np.ndarray, np.ndarray] | None = None
                     ) -> np.ndarray:
    """Indices of the non-redundant rows of {A z <= b} within lo <= z <= hi (Clarkson).

    For every candidate row i: maximize a_i' z over the rows found so far (plus a_i' z <=
    b_i + 1 to keep the LP bounded); if the optimum is <= b_i the row is redundant,
    otherwise the ray from an interior point to the optimizer first hits a non-redundant row,
    which joins the kept set. ``fixed = (A_f, b_f)``: rows that are always part of the set
    (and of every LP) but are not candidates. Raises :class:`EmptySetError` if the set has
    no interior.
    """
    A = np.asarray(A, float)
    b = np.asarray(b, float)
    cand = np.flatnonzero(~trivially_redundant(A, b, lo, hi))
    if cand.size == 0:
        return cand
    Ac, bc = A[cand], b[cand]
    if fixed is not None:
        Af, bf = np.asarray(fixed[0], float), np.asarray(fixed[1], float)
        zc, _ = chebyshev_center(np.vstack([Ac, Af]), np.concatenate([bc, bf]), lo, hi)
    else:
        Af, bf = np.zeros((0, A.shape[1])), np.zeros(0)
        zc, _ = chebyshev_center(Ac, bc, lo, hi)
    slack = bc - Ac @ zc
    kept: list[int] = []
    kept_set: set[int] = set()
    bounds = list(zip(lo, hi))
    # rows most violated by the box corners first: finds the big facets early
    order = np.argsort(slack)
    for i in order:
        if i in kept_set:
            continue
        while True:
            rows = kept + [i]
            Aub = np.vstack([Af, Ac[rows]])
            bub = np.concatenate([bf, bc[rows]])
            bub[-1] += 1.0
            res = linprog(-Ac[i], A_ub=Aub, b_ub=bub, bounds=bounds, method="highs")
            if res.status != 0:
                raise RuntimeError(f"redundancy LP failed: {res.message}")
            if -res.fun <= bc[i] + tol:
                break                      # redundant
            j, _ = _first_hit(Ac, slack, res.x - zc)
            if j in kept_set:               # numerical tie: keep i itself
                j = i
            kept.append(j)
            kept_set.add(j)
            if j == i:
                break
    return np.sort(cand[np.array(kept, dtype=int)]) if kept else np.array([], dtype=int)


def nonredundant_lower_bound(A: np.ndarray, b: np.ndarray, lo: np.ndarray, hi: np.ndarray,
                             rays: int, rng: np.random.Generator, batch: int = 64) -> int:
    """Number of distinct rows first hit by ``rays`` random rays from the Chebyshev centre
    (each such row is non-redundant, so this is a lower bound of the exact count)."""
    cand = np.flatnonzero(~trivially_redundant(A, b, lo, hi))
    if cand.size == 0:
        return 0
    Ac, bc = A[cand], b[cand]
    zc, _ = chebyshev_center(Ac, bc, lo, hi)
    slack = bc - Ac @ zc
    s = 0.5 * (hi - lo)
    hits: set[int] = set()
    done = 0
    while done < rays:
        k = min(batch, rays - done)
        D = rng.standard_normal((A.shape[1], k)) * s[:, None]
        den = Ac @ D
        with np.errstate(divide="ignore", invalid="ignore"):
            t = np.where(den > 1e-14, slack[:, None] / den, np.inf)
        j = np.argmin(t, axis=0)
        tj = t[j, np.arange(k)]
        # the domain box: a ray leaving the box first hits no sampled row inside the domain
        with np.errstate(divide="ignore", invalid="ignore"):
            tb = np.where(D > 0, (hi - zc)[:, None] / D, np.where(D < 0, (lo - zc)[:, None] / D, np.inf))
        tbox = tb.min(axis=0)
        hits.update(int(x) for x in j[tj <= tbox])
        done += k
    return len(hits)
