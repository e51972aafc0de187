"""Move blocking of the correction terms v, and the removal of rows it makes redundant.

With the policy ``u_l = K dx_l + v_l`` over T steps, blocks of lengths ``(L_1, .., L_B)``
(``sum L_b = T``, each ``L_b >= 1``) hold v constant over each block:

    v_l = vtilde_b  for  l in block b,        v = M vtilde,

with ``M`` (T m x B m) the 0/1 block-repetition matrix, per input (``M = Mb kron I_m``). The
prediction keeps its T steps (the paper's 1.5 s); only the free decisions shrink from T m
to B m. The loop design's arrays (:class:`~smpc_autopilot.loop_design.LoopDesign`) become

    S    -> blkdiag(I, M)' S blkdiag(I, M)       (the expected cost of z = [dx; M vtilde])
    G_v  -> G_v M,    G_t -> G_t M,              (G_x, G_ax, G_u, h unchanged)
    v_lo, v_hi -> per block: the largest lower and the smallest upper bound of its steps.

``G_t M`` bounds ``|v|`` exactly because every row of M holds exactly one 1: each v_l equals
exactly one vtilde_b, so ``|v| = M |vtilde|`` and ``t >= |vtilde|`` gives ``M t >= |v|``
with equality at the optimum.

**The chance constraints keep their meaning.** Every sampled half-space of the design is
``a_i' [dx; v] <= b_i`` for all v; restricted to the blocked subspace it is the same
half-space evaluated at ``v = M vtilde``, i.e. the sampled constraint of the blocked
parametrization: the blocked scenario programme is the full one with the decisions
restricted, and its rows (the compressed rows and the final reduction imply every sampled
row for every v, hence for every blocked v) imply every sampled row. The sample count stays
the full design's ``Ntilde(T m, eps, delta)``; the blocked decision has ``zeta = B m``, which
would need fewer samples, so keeping the full count is conservative.

**Rows redundant in the blocked space** are then removed (:func:`redundant_rows`): in the
variables ``w = [dx; s; vtilde; t; du]`` with ``s >= |dx|``, ``t >= |vtilde|``, dx in the
design domain ``|dx| <= dx_domain`` (the online step solves the hard QP only there;
outside it the autopilot applies its fallback), vtilde in its box, and the trim offset du
(the rhs term ``- G_u du``) anywhere in ``[u_min - u_trim, u_max - u_trim]``, one HiGHS LP
per row maximises the row's left side over the other rows still kept:

    max_w  a_i' w   s.t.  a_j' w <= h_j (j kept, j != i),  fixed |.| rows,  the box.

If the maximum is at most ``h_i`` minus a tolerance (relative to the row's range over the
box, on the safe side) the row can never be active where the hard QP is solved, and it
goes; rows are tested one after another against the rows still kept, so two rows that imply
each other never both go. The lifted s only enlarges the LP's feasible set (s = |dx| is one
of its points), so the test is conservative. The hard QP's feasible set, hence its solution,
is unchanged for every dx in the domain and every du in its box. The first-step input rows
are always kept (the soft QP keeps them hard). The fallbacks are not covered: the
exact-penalty soft QP (:class:`~smpc_autopilot.qp.SoftLoopQP`, used outside the domain or
when the hard QP is infeasible) relaxes the rows that implied a removed one, so it no longer
penalises that row, and its solution can differ from the unreduced design's (as for the
design's own final reduction).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping

import numpy as np
from scipy.optimize import linprog

from .feasibility import box_corners, qp_feasible

__all__ = ["check_blocks", "block_matrix", "block_design", "block_smpc_design",
           "redundant_rows", "REDUNDANCY_TOLERANCE"]

#: A row goes only if its maximum is below its right-hand side by this share of the row's
#: range over the box (the safe side of the LP's tolerances).
REDUNDANCY_TOLERANCE = 1e-7


def check_blocks(blocks, horizon_steps: int) -> tuple[int, ...]:
    """The blocks as a tuple of ints, or ValueError (one line) when they are not positive
    integers summing to ``horizon_steps``."""
    try:
        out = tuple(blocks)
    except TypeError:
        raise ValueError(f"input_blocks: expected a list of positive integers, "
                         f"got {blocks!r}") from None
    if not out or any(isinstance(b, bool) or not isinstance(b, (int, np.integer)) or b < 1
                      for b in out):
        raise ValueError(f"input_blocks: expected positive integers, got {list(out)!r}")
    out = tuple(int(b) for b in out)
    if sum(out) != horizon_steps:
        raise ValueError(f"input_blocks: the block lengths {list(out)} sum to {sum(out)}, "
                         f"not to the horizon {horizon_steps}")
    return out


def block_matrix(blocks, m: int) -> np.ndarray:
    """``M`` (T m x B m) with ``v = M vtilde``: v_l = vtilde_b for the steps l of block b,
    per input (v ordered ``[v_0; ..; v_{T-1}]``, each of m inputs)."""
    T, B = int(sum(blocks)), len(blocks)
    Mb = np.zeros((T, B))
    start = 0
    for b, length in enumerate(blocks):
        Mb[start:start + length, b] = 1.0
        start += length
    return np.kron(Mb, np.eye(m))


def _blocked_bounds(lo: np.ndarray, hi: np.ndarray, M: np.ndarray) -> tuple:
    """Per block the tightest bounds of its steps (each column of M picks its steps)."""
    sel = M.T > 0.5
    return (np.array([lo[s].max() for s in sel]), np.array([hi[s].min() for s in sel]))


def _lifted(loop, du_box):
    """Rows ``[G_x G_ax G_v G_t G_u]``, the fixed |.| rows and the box of w (module
    docstring)."""
    n, nv, m = loop.G_x.shape[1], loop.G_v.shape[1], loop.m
    G_u = np.zeros((len(loop.h), m)) if loop.G_u is None else np.asarray(loop.G_u, float)
    A = np.hstack([loop.G_x, loop.G_ax, loop.G_v, loop.G_t, G_u])
    In, Iv = np.eye(n), np.eye(nv)
    Znv, Znm, Zvm = np.zeros((n, nv)), np.zeros((n, m)), np.zeros((nv, m))
    fixed = np.vstack([np.hstack([In, -In, Znv, Znv, Znm]), np.hstack([-In, -In, Znv, Znv, Znm]),
                       np.hstack([Znv.T, Znv.T, Iv, -Iv, Zvm]),
                       np.hstack([Znv.T, Znv.T, -Iv, -Iv, Zvm])])
    dom = np.asarray(loop.dx_domain, float)
    tmax = np.maximum(np.abs(loop.v_lo), np.abs(loop.v_hi))
    lo = np.concatenate([-dom, np.zeros(n), loop.v_lo, np.zeros(nv), du_box[0]])
    hi = np.concatenate([dom, dom, loop.v_hi, tmax, du_box[1]])
    return A, fixed, lo, hi


def redundant_rows(loop, du_box=None, protect=None, tol: float = REDUNDANCY_TOLERANCE
                   ) -> np.ndarray:
    """Indices of the rows of ``loop`` kept after removing those that can never be active
    where the hard QP is solved (module docstring), in their original order.

    ``du_box = (lo, hi)``: the trim offsets the step may use (default: every input within
    the absolute limits, ``[u_min - u_trim, u_max - u_trim]``); ``protect``: a boolean
    mask of rows always kept (default: the ``first_step_input`` rows)."""
    if du_box is None:
        du_box = (np.asarray(loop.u_min) - loop.u_trim, np.asarray(loop.u_max) - loop.u_trim)
    if protect is None:
        kinds = np.array(loop.info.get("row_kinds", ["state"] * len(loop.h)))
        protect = kinds == "first_step_input"
    A, fixed, lo, hi = _lifted(loop, du_box)
    h = np.asarray(loop.h, float)
    bounds = list(zip(lo, hi))
    # each row's largest value over the box alone, and its range there (the tolerance scale)
    box_max = np.maximum(A * lo, A * hi).sum(axis=1)
    span = np.abs(A) @ (hi - lo) + 1e-300
    kept = np.ones(len(h), bool)
    for i in range(len(h)):
        if protect[i]:
            continue
        if box_max[i] <= h[i] - tol * span[i]:
            kept[i] = False
            continue
        others = kept.copy()
        others[i] = False
        res = linprog(-A[i], A_ub=np.vstack([fixed, A[others]]),
                      b_ub=np.concatenate([np.zeros(len(fixed)), h[others]]),
                      bounds=bounds, method="highs")
        if res.status == 2:   # the QP is infeasible everywhere: nothing can be removed
            return np.arange(len(h))
        if res.status == 0 and -res.fun <= h[i] - tol * span[i]:
            kept[i] = False
    return np.flatnonzero(kept)


def _info_with(info, **changes):
    """``info`` with some fields changed: a record (:class:`~smpc_autopilot.loop_design.
    LoopDesignInfo`) replaced, a plain mapping (a test's stand-in) copied."""
    if dataclasses.is_dataclass(info):
        return dataclasses.replace(info, **changes)
    return {**dict(info if isinstance(info, Mapping) else {}), **changes}


def _feasible(loop, dx: np.ndarray) -> bool:
    """Whether the loop's hard QP has a feasible point at ``dx`` (trim offset 0)."""
    return qp_feasible(loop.G_v, loop.G_t, loop.rhs(dx), loop.v_lo, loop.v_hi)


def _certified(loop) -> bool:
    """The design's recursive-feasibility argument redone for the blocked QP: feasible at
    every corner of the first-step target box C (its D_R rows land every step in C, and the
    QP's feasible set of dx is convex)."""
    c = float(loop.info.get("first_step_set_scale") or 0.0)
    if c <= 0.0:
        return False
    return all(_feasible(loop, x) for x in box_corners(c * np.asarray(loop.state_box)))


def block_design(loop, blocks, reduce: bool = True, du_box=None):
    """The loop design (a :class:`~smpc_autopilot.loop_design.LoopDesign`, or one of the same
    fields) with v blocked by ``blocks`` (module docstring), of the same type.

    Parameters
    ----------
    loop : LoopDesign
    blocks : sequence of int
        Block lengths, positive, summing to ``loop.horizon_steps`` (ValueError otherwise).
    reduce : bool
        Remove the rows redundant in the blocked space (:func:`redundant_rows`).
    du_box : (ndarray, ndarray), optional
        Passed to :func:`redundant_rows`.

    Blocks of all ones return the design itself (the same arrays: no row is removed).
    """
    blocks = check_blocks(blocks, loop.horizon_steps)
    n, m = loop.n, loop.m
    info = _info_with(loop.info, input_blocks=list(blocks))
    if all(b == 1 for b in blocks):
        # M = I: the design itself (the same arrays, the same QP)
        return dataclasses.replace(loop, info=info)
    M = block_matrix(blocks, m)
    E = np.zeros((n + M.shape[0], n + M.shape[1]))
    E[:n, :n] = np.eye(n)
    E[n:, n:] = M
    S = E.T @ loop.S @ E
    v_lo, v_hi = _blocked_bounds(np.asarray(loop.v_lo, float), np.asarray(loop.v_hi, float), M)
    kinds = np.array(info.get("row_kinds", ["state"] * len(loop.h)))
    blocked = dataclasses.replace(loop, S=0.5 * (S + S.T), G_v=loop.G_v @ M, G_t=loop.G_t @ M,
                                  v_lo=v_lo, v_hi=v_hi, info=info)
    rows_before = len(blocked.h)
    if reduce:
        keep = redundant_rows(blocked, du_box)
        blocked = dataclasses.replace(
            blocked, G_v=blocked.G_v[keep], G_t=blocked.G_t[keep], G_x=blocked.G_x[keep],
            G_ax=blocked.G_ax[keep], h=blocked.h[keep],
            G_u=None if blocked.G_u is None else blocked.G_u[keep])
        kinds = kinds[keep]
    counts = {k: {"before": c["before"], "after": int(np.sum(kinds == k))}
              for k, c in (info.get("counts_by_kind") or {}).items()}
    certified = bool(info.get("recursive_feasibility_certified")) and _certified(blocked)
    info = _info_with(info, rows_before_blocking_reduction=int(rows_before),
                      constraints_after_reduction=int(len(blocked.h)), counts_by_kind=counts,
                      row_kinds=kinds.tolist(),
                      feasible_at_trim=_feasible(blocked, np.zeros(n)),
                      recursive_feasibility_certified=certified)
    return dataclasses.replace(blocked, info=info)


def block_smpc_design(design, settings, cache_path, key):
    """Both loops of an unblocked :class:`~smpc_autopilot.loop_design.SMPCDesign` blocked by
    ``settings.input_blocks`` (:func:`block_design`), as the design of ``settings`` stored at
    ``cache_path`` under ``key`` (:func:`smpc_autopilot.design.design_smpc` caches it)."""
    blocks = settings.input_blocks
    return dataclasses.replace(design, settings=settings, cache_path=cache_path,
                               cache_hit=False, key=key,
                               longitudinal=block_design(design.longitudinal, blocks),
                               lateral=block_design(design.lateral, blocks))
