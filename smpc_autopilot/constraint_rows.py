"""The online QP's constraint rows of a loop, as the offline design builds them.

A row of the QP in v with dx fixed (:mod:`smpc_autopilot.design`) is

    G_v v + G_t t <= h - G_x dx - G_ax |dx| - G_u du_trim

with its kind (``"state"``, ``"input"``, ``"terminal_input"``, ``"first_step_input"``,
``"first_step_robust"``, ...). :class:`ConstraintRows` collects rows one at a time from a
row ``a = [a_x; a_v]`` of z = [dx; v]; :class:`ConstraintSet` is the stacked arrays;
:func:`final_reduction` drops the rows the others imply.

The SMPC's rows, in the order :func:`~smpc_autopilot.design.design_loop` adds them:
:func:`add_sampled_rows` (the sampled tightened state, input and terminal rows, each group
reduced), :func:`add_first_step_rows` (the exact first-step input rows and the first-step
robust set D_R into the largest certified box C), then :func:`final_rows` (stacked, with the
rows the others imply removed); :class:`RowTally` counts them.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .feasibility import box_corners, certify_first_step_set, qp_feasible
from .loop_problem import LoopProblem
from .reduction import EmptySetError, compress, partition_cells, remove_redundant
from .settings import SMPCSettings
from .tightening import first_step_input_rows, first_step_robust_rows, sampled_groups
from .uncertainty import UncertainModel

__all__ = ["ConstraintRows", "ConstraintSet", "input_sign_row", "final_reduction", "RowTally",
           "add_sampled_rows", "first_step_set_scale", "add_first_step_rows", "final_rows"]


def input_sign_row(kind: str, index: int, side: float, m: int) -> np.ndarray:
    """The ``G_u`` row of a sampled row: ``side`` on input ``index`` for input rows."""
    gu = np.zeros(m)
    if kind in ("input", "terminal_input"):
        gu[index] = side
    return gu


@dataclass(frozen=True)
class ConstraintSet:
    """Stacked rows (one per row of every array, in order).

    Attributes
    ----------
    G_x, G_ax : ndarray (rows, n)
    G_v, G_t : ndarray (rows, T m)
    G_u : ndarray (rows, m)
    h : ndarray (rows,)
    kinds : ndarray of str (rows,)
    """

    G_x: np.ndarray
    G_ax: np.ndarray
    G_v: np.ndarray
    G_t: np.ndarray
    G_u: np.ndarray
    h: np.ndarray
    kinds: np.ndarray

    def __len__(self) -> int:
        return len(self.h)

    def select(self, keep: np.ndarray) -> ConstraintSet:
        """The rows ``keep`` (indices or a mask), in that order."""
        return ConstraintSet(G_x=self.G_x[keep], G_ax=self.G_ax[keep], G_v=self.G_v[keep],
                             G_t=self.G_t[keep], G_u=self.G_u[keep], h=self.h[keep],
                             kinds=self.kinds[keep])


@dataclass
class ConstraintRows:
    """Rows collected one at a time (:meth:`add`), stacked by :meth:`stacked`.

    Parameters
    ----------
    n, m : int
        States and inputs of the loop.
    decisions : int
        T m, the length of v.
    """

    n: int
    m: int
    decisions: int
    kinds: list = field(default_factory=list)
    G_x: list = field(default_factory=list)
    G_ax: list = field(default_factory=list)
    G_v: list = field(default_factory=list)
    G_t: list = field(default_factory=list)
    G_u: list = field(default_factory=list)
    h: list = field(default_factory=list)

    def __len__(self) -> int:
        return len(self.h)

    def add(self, kind: str, a: np.ndarray, beta: float, ax: np.ndarray | None = None,
            at: np.ndarray | None = None, gu: np.ndarray | None = None) -> None:
        """One row ``a[:n] dx + a[n:] v + ax |dx| + at t <= beta`` (zeros where None)."""
        n = self.n
        self.G_u.append(np.zeros(self.m) if gu is None else gu)
        self.G_x.append(a[:n])
        self.G_v.append(a[n:])
        self.G_ax.append(np.zeros(n) if ax is None else ax)
        self.G_t.append(np.zeros(self.decisions) if at is None else at)
        self.h.append(beta)
        self.kinds.append(kind)

    def stacked(self) -> ConstraintSet:
        """The rows so far as arrays."""
        return ConstraintSet(G_x=np.array(self.G_x), G_ax=np.array(self.G_ax),
                             G_v=np.array(self.G_v), G_t=np.array(self.G_t),
                             G_u=np.array(self.G_u), h=np.array(self.h),
                             kinds=np.array(self.kinds))


def final_reduction(rows: ConstraintSet, dx_domain: np.ndarray, v_box: np.ndarray,
                    protect: np.ndarray) -> np.ndarray:
    """Exact redundancy removal of the QP's own rows, in the lifted variables
    (dx, s, v, t) with s >= |dx| and t >= |v| as fixed rows; dx within the domain. A row is
    dropped only if the others imply it there, so the feasible set does not change.
    Returns the indices kept (``protect`` rows always kept)."""
    G_x, G_ax, G_v, G_t, h = rows.G_x, rows.G_ax, rows.G_v, rows.G_t, rows.h
    n, nv = G_x.shape[1], G_v.shape[1]
    A = np.hstack([G_x, G_ax, G_v, G_t])
    In, Iv = np.eye(n), np.eye(nv)
    Zn, Zv, Znv = np.zeros((n, n)), np.zeros((nv, nv)), np.zeros((n, nv))
    fixed_A = np.vstack([
        np.hstack([In, -In, Znv, Znv]), np.hstack([-In, -In, Znv, Znv]),
        np.hstack([Znv.T, Znv.T, Iv, -Iv]), np.hstack([Znv.T, Znv.T, -Iv, -Iv])])
    fixed_b = np.zeros(2 * n + 2 * nv)
    lo = np.concatenate([-dx_domain, np.zeros(n), -v_box, np.zeros(nv)])
    hi = np.concatenate([dx_domain, dx_domain, v_box, v_box])
    cand = np.flatnonzero(~protect)
    try:
        keep = remove_redundant(A[cand], h[cand], lo, hi,
                                fixed=(np.vstack([fixed_A, A[protect]]),
                                       np.concatenate([fixed_b, h[protect]])))
    except EmptySetError:
        return np.arange(len(h))
    return np.sort(np.concatenate([np.flatnonzero(protect), cand[keep]]))


@dataclass
class RowTally:
    """Rows counted while a loop's rows are built: ``by_kind`` ``{kind: {"before", "after"}}``
    (reduced rows), ``sampled`` every row before reduction, ``empty_groups`` the groups
    whose reduction found an empty set."""

    by_kind: dict = field(default_factory=dict)
    sampled: int = 0
    empty_groups: int = 0


def add_sampled_rows(rows: ConstraintRows, tally: RowTally, model: UncertainModel,
                     problem: LoopProblem, K: np.ndarray, samples, settings: SMPCSettings
                     ) -> None:
    """The sampled tightened rows of every group (state, input, terminal), each group
    compressed into cells or cleared of redundant rows (``settings.reduction_method``)."""
    T, n, m = problem.horizon_steps, model.n, model.m
    zlo, zhi = problem.z_lo, problem.z_hi
    zscale = np.concatenate([problem.box, problem.v_box])
    for grp in sampled_groups(model, K, samples, problem.spec, T):
        key = grp.kind
        c = tally.by_kind.setdefault(key, {"before": 0, "after": 0})
        cells = (partition_cells(grp.normals, zscale, settings.compress_cells)
                 if settings.reduction_method == "compress" else None)
        for side, (A, b) in zip((1.0, -1.0), grp.one_sided()):
            c["before"] += len(b)
            tally.sampled += len(b)
            gu = input_sign_row(grp.kind, grp.index, side, m)
            if cells is not None:
                for idx in cells:
                    row = compress(A[idx], b[idx], n)
                    rows.add(key, row.a, row.beta, ax=row.dabs_x, at=row.dabs_v, gu=gu)
                    c["after"] += 1
            else:
                # rows at step l involve v_0 .. v_l (input rows carry v_l itself)
                d_eff = n + min(grp.step + 1, T) * m
                try:
                    keep = remove_redundant(A[:, :d_eff], b, zlo[:d_eff], zhi[:d_eff])
                except EmptySetError:
                    # an empty sampled set stays empty: never replaced by a larger one
                    raise ValueError(f"{model.name}: the sampled set of {key} rows at step "
                                     f"{grp.step} is empty in the design domain (noise too "
                                     "large for the state box)") from None
                for i in keep:
                    rows.add(key, A[i], float(b[i]), gu=gu)
                c["after"] += len(keep)


def first_step_set_scale(model: UncertainModel, problem: LoopProblem, K: np.ndarray,
                         base: ConstraintSet, settings: SMPCSettings) -> tuple[float, bool]:
    """(c, certified) of :func:`~smpc_autopilot.feasibility.certify_first_step_set` for the
    rows ``base`` plus D_R into C = {|dx| <= c box}."""
    T, n, m = problem.horizon_steps, model.n, model.m
    box, noise, v_box = problem.box, problem.noise, problem.v_box
    G_v0, G_t0, G_x0, G_ax0, h0 = base.G_v, base.G_t, base.G_x, base.G_ax, base.h
    c_min = float(np.max(noise / box)) if np.any(noise > 0) else 0.0

    def all_feasible(scale):
        AR, bR = first_step_robust_rows(model, K, problem.spec, T, scale=scale)
        Gv = np.vstack([G_v0, AR[:, n:]])
        Gt = np.vstack([G_t0, np.zeros((len(bR), T * m))])
        for corner in box_corners(scale * box):
            r = np.concatenate([h0 - G_x0 @ corner - G_ax0 @ np.abs(corner),
                                bR - AR[:, :n] @ corner])
            if not qp_feasible(Gv, Gt, r, -v_box, v_box):
                return False
        return True

    return certify_first_step_set(all_feasible, c_min, settings.first_step_set_max)


def add_first_step_rows(rows: ConstraintRows, tally: RowTally, model: UncertainModel,
                        problem: LoopProblem, K: np.ndarray, settings: SMPCSettings
                        ) -> tuple[float, bool]:
    """The exact first-step input rows, then the first-step robust set D_R into a box C on
    which the whole QP is feasible (reduced). Returns C's (scale, certified)."""
    T, n, m = problem.horizon_steps, model.n, model.m
    A0, b0 = first_step_input_rows(K, problem.spec, T)
    tally.by_kind["first_step_input"] = {"before": len(b0), "after": len(b0)}
    for a, bval, gu in zip(A0, b0, np.vstack([np.eye(m), -np.eye(m)])):
        rows.add("first_step_input", a, float(bval), gu=gu)
    scale, certified = first_step_set_scale(model, problem, K, rows.stacked(), settings)
    AR, bR = first_step_robust_rows(model, K, problem.spec, T, scale=scale)
    d_eff = n + m
    try:
        keepR = remove_redundant(AR[:, :d_eff], bR, problem.z_lo[:d_eff],
                                 problem.z_hi[:d_eff])
    except EmptySetError:
        keepR = np.arange(len(bR))
        tally.empty_groups += 1
    tally.by_kind["first_step_robust"] = {"before": len(bR), "after": len(keepR)}
    for i in keepR:
        rows.add("first_step_robust", AR[i], float(bR[i]))
    tally.sampled += len(b0) + len(bR)
    return scale, certified


def final_rows(rows: ConstraintRows, tally: RowTally, problem: LoopProblem,
               settings: SMPCSettings) -> ConstraintSet:
    """The stacked rows, cleared of the rows the others imply when
    ``settings.final_redundancy_removal`` (the tally's ``after`` counts updated)."""
    out = rows.stacked()
    if settings.final_redundancy_removal:
        keep = final_reduction(out, problem.dx_domain, problem.v_box,
                               protect=out.kinds == "first_step_input")
        out = out.select(keep)
        for key in tally.by_kind:
            tally.by_kind[key]["after"] = int(np.sum(out.kinds == key))
    return out
