"""The online QP of one loop, behind one small interface with two backends (piqp, DAQP).

For the measured deviation dx, in y = [v; t] (t only when the design has |v| terms):

    min_y  0.5 y' H y + c(dx)' y,       H = 2 blkdiag(S_vv, rho I) / s,  c = 2 [S_vx dx; 0] / s
    s.t.   [G_v  G_t] y <= h - G_x dx - G_ax |dx| - G_u du_trim,
           v - t <= 0,  -v - t <= 0,  v_lo <= v <= v_hi,  0 <= t <= max(|v_lo|, |v_hi|),

which is  min_v z' S z  up to the constant dx' S_xx dx (s scales the cost to order one;
rho = 1e-9 keeps H positive definite for DAQP and is used by both backends so that they
solve the same problem). Only c and the right-hand side change from step to step: each
backend is set up once and then updated. DAQP (active set) is warm-started from its previous
working set; piqp (interior point) has no primal warm start, reuses its setup and gets the
QP split exactly into v = p - n, t = p + n, so that the |v| <= t rows are bounds
(:class:`_PiqpBackend`).

Before a backend is called, the step checks the unconstrained optimum (exact, no
approximation): with t = |v| (optimal for a given v, since G_t >= 0) the lifted QP is

    min_v  0.5 v' H_eff v + c_v' v   s.t.  G_v v + G_t |v| <= rhs,  v_lo <= v <= v_hi,

with H_eff = H_vv + H_tt (both blocks' regularisation), a strictly convex problem over a
convex set. Its unconstrained minimiser v* = -H_eff^-1 c_v = M dx is therefore the QP's
solution whenever it satisfies every row and bound, and then no solver runs (status
``UNCONSTRAINED_OPTIMAL``, 0 iterations). In closed loop most steps are of this kind
(``scripts/benchmark.py --only smpc`` reports the share); the solver serves the others.

:class:`SoftLoopQP` is the safety net: the same rows with an l1 slack per relaxed row,

    min  0.5 y' H y + c' y + mu 1' sigma + 0.5 eps sigma' sigma
    s.t. [G_v G_t] y - E sigma <= rhs,  sigma >= 0,

an exact penalty (Kerrigan & Maciejowski, 2000): with mu above the largest multiplier of
the hard QP's rows, its solution is the hard QP's whenever that is feasible. The rows kept
hard (E has no column for them) are the first-step input rows, which ``v_0`` can always meet.
"""

from __future__ import annotations

import time
import weakref
from dataclasses import dataclass
from typing import Callable, NamedTuple, Protocol

import numpy as np

__all__ = ["QPSolution", "QPData", "QPBackend", "LoopQP", "SoftLoopQP", "make_backend",
           "register_backend", "BACKENDS", "estimate_multiplier_bound", "UNCONSTRAINED_OPTIMAL"]

#: piqp's absolute tolerance (relative: a tenth of it). A solved QP is polished on its
#: active set afterwards (:class:`_PiqpBackend`), so piqp only has to find that set: at 1e-8
#: the polish served every constrained QP of a 60 s paddy flight at horizons 15 and 3 (the
#: result DAQP's to 1e-11) with one interior-point iteration fewer than at 1e-9; at 1e-7 it
#: failed on 2 of 597 and left those 1.2e-5 from the optimum. Without the polish 1e-9 kept
#: the first-step input within 7e-5 of a 1e-11 solve, a tenth of a 1 us servo step
#: (``scripts/benchmark.py --only smpc``: ``max_abs_v0_difference_to_tight``).
PIQP_EPS_ABS = 1e-8


@dataclass(frozen=True)
class QPData:
    """The arrays a :class:`LoopQP` is built from (a :class:`~smpc_autopilot.design.LoopDesign`
    has the same names). ``c_const`` is a constant linear cost on the decision (zero for the
    hard QP) and ``abs_count`` the number of leading decisions whose |.| the ``G_t`` columns
    bound (all of v for a design)."""

    S: np.ndarray
    G_v: np.ndarray
    G_t: np.ndarray
    G_x: np.ndarray
    G_ax: np.ndarray
    h: np.ndarray
    v_lo: np.ndarray
    v_hi: np.ndarray
    G_u: np.ndarray | None = None
    c_const: np.ndarray | None = None
    abs_count: int | None = None


class QPSolution(NamedTuple):
    """One solve: ``v`` (the decision sequence), status text, success flag, iterations and
    the wall time of update + solve in s. A named tuple, as the autopilot's step records:
    one or more are built every control step."""

    v: np.ndarray
    status: str
    ok: bool
    iterations: int
    solve_time_s: float


#: The status text of a step served by the unconstrained optimum (module docstring).
UNCONSTRAINED_OPTIMAL = "UNCONSTRAINED_OPTIMAL"


class LoopQP:
    """QP data of one loop (from a :class:`~smpc_autopilot.design.LoopDesign`-like object with
    ``S, G_v, G_t, G_x, G_ax, h, v_lo, v_hi``) plus a backend.

    ``unconstrained_check`` (default True) returns the unconstrained optimum without calling
    the backend when it is feasible (module docstring); it applies only where it is exact
    (no constant linear cost, G_t >= 0)."""

    def __init__(self, design, backend: str = "piqp", unconstrained_check: bool = True):
        n = design.G_x.shape[1]
        S = np.asarray(design.S, float)
        self.n = n
        self.nv = S.shape[0] - n
        self.with_t = bool(np.any(design.G_t != 0.0))
        n_abs = getattr(design, "abs_count", None)
        n_abs = self.nv if n_abs is None else int(n_abs)
        self.nt = n_abs if self.with_t else 0
        Svv = S[n:, n:]
        self.scale = float(np.max(np.abs(Svv))) or 1.0
        self._Sxv2 = 2.0 * S[n:, :n] / self.scale          # c_v = Sxv2 @ dx
        ny = self.nv + self.nt
        H = np.zeros((ny, ny))
        H[:self.nv, :self.nv] = 2.0 * Svv / self.scale
        rho = 1e-9
        if self.with_t:
            H[self.nv:, self.nv:] = rho * np.eye(self.nt)
        H[:self.nv, :self.nv] += rho * np.eye(self.nv)
        self.H = 0.5 * (H + H.T)
        G_t = np.asarray(design.G_t, float)[:, :self.nt]
        rows = [np.hstack([design.G_v, G_t]) if self.with_t else np.asarray(design.G_v)]
        if self.with_t:
            I = np.eye(self.nv)[:self.nt]
            It = np.eye(self.nt)
            rows += [np.hstack([I, -It]), np.hstack([-I, -It])]
        self.G = np.ascontiguousarray(np.vstack(rows))
        self.m_design = design.G_v.shape[0]
        self._h = np.asarray(design.h, float)
        self._Gx = np.asarray(design.G_x, float)
        self._Gax = np.asarray(design.G_ax, float)
        self._has_abs = bool(np.any(self._Gax != 0.0))
        g_u = getattr(design, "G_u", None)
        self._Gu = None if g_u is None else np.asarray(g_u, float)
        # rhs = h - R [dx; |dx|; du_trim], the parts the design has
        self._R = np.ascontiguousarray(np.hstack(
            [self._Gx] + ([self._Gax] if self._has_abs else [])
            + ([self._Gu] if self._Gu is not None else [])))
        self._z = np.zeros(self._R.shape[1])  # [dx; |dx|; du_trim], refilled per step
        lo = np.asarray(design.v_lo, float)
        hi = np.asarray(design.v_hi, float)
        if self.with_t:
            self.y_lo = np.concatenate([lo, np.zeros(self.nt)])
            self.y_hi = np.concatenate([hi, np.maximum(np.abs(lo), np.abs(hi))[:self.nt]])
        else:
            self.y_lo, self.y_hi = lo, hi
        self._c = np.zeros(ny)
        c_const = getattr(design, "c_const", None)
        self._c_const = None if c_const is None else np.asarray(c_const, float) / self.scale
        self.backend_name = backend
        self.backend = make_backend(backend, self)
        #: the last solve's multipliers of the design rows first (then, except for piqp's
        #: split QP, of the |v| <= t rows); None: not known
        self.multipliers = None
        #: ``M`` of the v-problem's unconstrained minimiser ``v* = M dx`` (module docstring),
        #: where t = |v| is optimal (no constant linear cost, G_t >= 0); else None
        self.free_map = None
        if self._c_const is None and bool(np.all(G_t >= 0.0)):
            H_eff = self.H[:self.nv, :self.nv].copy()
            if self.with_t:
                H_eff[:self.nt, :self.nt] += self.H[self.nv:, self.nv:]
            self.free_map = -np.linalg.solve(H_eff, self._Sxv2)
        self._free = None
        # the multipliers of a step at the unconstrained optimum (no row active), shared
        self._no_multipliers = np.zeros(self.G.shape[0])
        self._no_multipliers.flags.writeable = False
        if unconstrained_check and self.free_map is not None:
            I = np.eye(self.nv)
            # the rows and both bounds as one check  C [v; |v|] <= [rhs; hi; -lo]
            C = np.zeros((self.m_design + 2 * self.nv, ny))
            C[:self.m_design] = self.G[:self.m_design]
            C[self.m_design:self.m_design + self.nv, :self.nv] = I
            C[self.m_design + self.nv:, :self.nv] = -I
            # (C, [rhs; hi; -lo] with the rhs part filled per step, a buffer for [v; |v|])
            self._free = (np.ascontiguousarray(C),
                          np.concatenate([np.zeros(self.m_design), hi, -lo]), np.zeros(ny))

    def linear_term(self, dx: np.ndarray) -> np.ndarray:
        c = self._c
        c[:self.nv] = self._Sxv2 @ dx
        if self._c_const is not None:
            c[:self.nv] += self._c_const
        return c

    def rhs(self, dx: np.ndarray, du_trim: np.ndarray | None = None) -> np.ndarray:
        """``h - G_x dx - G_ax |dx| - G_u du_trim`` (then zeros for the |v| <= t rows); a
        new array (a backend may keep it), ``[dx; |dx|; du_trim]`` gathered in a buffer."""
        n, z = self.n, self._z
        if len(dx) != n:  # the buffer would broadcast what a product would refuse
            raise ValueError(f"dx: expected {n} values, got {len(dx)}")
        z[:n] = dx
        if self._has_abs:
            np.abs(dx, out=z[n:2 * n])
        if self._Gu is not None:
            # input limits about a scheduled trim
            z[z.size - self._Gu.shape[1]:] = 0.0 if du_trim is None else du_trim
        if self.G.shape[0] == self.m_design:  # no |v| <= t rows
            return self._h - self._R @ z
        out = np.empty(self.G.shape[0])
        np.subtract(self._h, self._R @ z, out=out[:self.m_design])
        out[self.m_design:] = 0.0
        return out

    def _unconstrained(self, dx: np.ndarray, rhs: np.ndarray) -> np.ndarray | None:
        """The unconstrained optimum ``v* = M dx`` if it meets every row and bound, else None
        (a buffer of this QP's, valid until the next call: the caller copies what it keeps)."""
        if self._free is None:
            return None
        C, limits, y = self._free
        np.matmul(self.free_map, dx, out=y[:self.nv])
        if self.with_t:
            np.abs(y[:self.nt], out=y[self.nv:])
        limits[:self.m_design] = rhs[:self.m_design]
        if (C @ y <= limits).all():
            return y
        return None

    def solve(self, dx: np.ndarray, du_trim: np.ndarray | None = None) -> QPSolution:
        """Build c(dx), h(dx) and solve; the time covers build + update + solve.

        ``du_trim`` is the scheduled trim input minus the design trim (None: none)."""
        t0 = time.perf_counter()
        h = self.rhs(dx, du_trim)
        x = self._unconstrained(dx, h)
        if x is not None:
            status, ok, it = UNCONSTRAINED_OPTIMAL, True, 0
            self.multipliers = self._no_multipliers
        else:
            c = self.linear_term(dx)
            x, status, ok, it = self.backend.solve(c, h)
            self.multipliers = getattr(self.backend, "multipliers", None)
        dt = time.perf_counter() - t0
        v = x[:self.nv].copy() if x is not None else np.zeros(self.nv)
        return QPSolution(v=v, status=status, ok=ok, iterations=it, solve_time_s=dt)


class QPBackend(Protocol):
    """What a :class:`LoopQP` needs of a solver: built once from the LoopQP (``H``, ``G``,
    ``y_lo``, ``y_hi``), then ``solve(c, h)`` per step returning ``(y or None, status text,
    solved, iterations)``. Register one with :func:`register_backend`."""

    def solve(self, c: np.ndarray, h: np.ndarray) -> tuple: ...


class _PiqpBackend:
    """piqp's dense interior-point solver, set up once, updated with c and h per solve.

    The lifted design QP goes in split: with ``y = T z``, ``v = p - n``, ``t = p + n``
    (T invertible), ``|v| <= t`` is exactly ``p >= 0, n >= 0``, so its 2 nv rows become
    bounds; the bounds ``v_lo <= v <= v_hi`` become ``p <= max(v_hi, 0)``,
    ``n <= max(-v_lo, 0)`` (the optimum has ``p n = 0``, as t = |v| there). The same
    optimum with 220 instead of 280 rows (longitudinal): 19 % less per iteration, 5-12 % less
    per solve (a slow urban run's solved QPs, at eps 1e-9 against the lifted QP at 1e-8).
    Otherwise (no |v| terms, or bounds that do not straddle 0) the QP goes in as it is.

    An infeasible solve leaves a Farkas certificate (piqp's row multipliers y >= 0 at the
    infeasibility it detects): with ``w = -G' y``, ``y' h + max(w, 0)' z_hi -
    max(-w, 0)' z_lo < 0`` proves ``{G z <= h, z_lo <= z <= z_hi}`` empty. It is kept and
    checked first on the next right-hand sides (one product): a QP it proves infeasible is
    reported so (status ``PRIMAL_INFEASIBLE_CERTIFIED``) without a solve. Exact, so nothing
    changes but the time: on a slow urban run's governed lateral steps it answers 76 % of the
    infeasible QPs.

    A solved QP is then polished (as OSQP does, Stellato et al., Math. Prog. Comp. 2020):
    the active set read off piqp's result (a row or bound whose multiplier exceeds its slack;
    of each split pair p_i, n_i the smaller at 0, as p n = 0 at the optimum) gives an
    equality-constrained QP whose KKT system is solved directly; the solution is taken when
    it meets every row and bound and its multipliers have the right signs (to 1e-9 of the
    right-hand side's scale), after up to three corrections of the guess (violated rows and
    bounds added, wrong-signed ones dropped), and piqp's own solution kept otherwise. So a
    solved step is the QP's exact optimum, not an interior point within eps of it: the
    ill-conditioned cost (R_elevator 3e-3 against Q 1e6) left piqp's first-step input up to
    6e-4 from DAQP's on a T = 3 design (the polished one: 4e-11)."""

    def __init__(self, qp: LoopQP):
        import piqp

        self._piqp = piqp
        self.solver = piqp.DenseSolver()
        s = self.solver.settings
        s.verbose = False
        s.compute_timings = False
        s.eps_abs = PIQP_EPS_ABS
        s.eps_rel = PIQP_EPS_ABS * 0.1
        # solved QPs take 11-20 iterations, infeasibility is detected in at most 33 (urban
        # flights); beyond 50 a solve only costs time before it is reported unsolved
        s.max_iter = 50
        s.num_threads = 1        # one core: the SIL loop and its neighbours share the machine
        # only c and h change between solves: the Ruiz scaling of H and G computed at setup
        # stays valid, and recomputing it per update cost 5-20 % of a solve
        s.preconditioner_reuse_on_update = True
        self.qp = qp
        self._first = True
        self.multipliers = None
        nv, m = qp.nv, qp.m_design
        lo, hi = qp.y_lo[:nv], qp.y_hi[:nv]
        self.split = (qp.with_t and qp.nt == nv and bool(np.all(lo <= 0.0))
                      and bool(np.all(hi >= 0.0)) and bool(np.all(qp.G[:m, nv:] >= 0.0)))
        if self.split:
            I = np.eye(nv)
            self._T = np.block([[I, -I], [I, I]])
            self._H = self._T.T @ qp.H @ self._T
            self._G = qp.G[:m] @ self._T
            self._lo = np.zeros(2 * nv)
            self._hi = np.concatenate([np.maximum(hi, 0.0), np.maximum(-lo, 0.0)])
        else:
            self._T = None
            self._H, self._G, self._lo, self._hi = qp.H, qp.G, qp.y_lo, qp.y_hi
        self._rows = m if self.split else qp.G.shape[0]
        self._certificate = None
        #: whether the last solve's solution is the polished one (class docstring)
        self.polished = False
        from scipy.linalg.lapack import dgesv

        self._gesv = dgesv

    def _certificate_for(self, y: np.ndarray) -> tuple:
        """``(y, b, s)`` of row multipliers ``y >= 0``: with ``w = -G' y`` the bounds' part
        ``b = max(w, 0)' z_hi - max(-w, 0)' z_lo`` and the magnitude ``s`` of its terms and of
        w's rounding (``|G|' y . max|z|``), neither depending on h."""
        w = -(self._G.T @ y)
        bound_terms = np.concatenate([np.maximum(w, 0.0) * self._hi,
                                      -np.maximum(-w, 0.0) * self._lo])
        z_max = np.maximum(np.abs(self._lo), np.abs(self._hi))
        return (y, float(np.sum(bound_terms)),
                float(np.sum(np.abs(bound_terms))) + float((np.abs(self._G).T @ y) @ z_max))

    @staticmethod
    def _proves_empty(certificate: tuple | None, h) -> bool:
        """Whether ``y' h + b < 0`` (Farkas: ``{G z <= h, bounds}`` is empty), by a margin
        above the rounding of every term."""
        if certificate is None:
            return False
        y, bound_part, magnitude = certificate
        yh = y * h
        value = float(np.sum(yh)) + bound_part
        return value < -1e-9 * max(1.0, float(np.sum(np.abs(yh))) + magnitude)

    def solve(self, c, h):
        h = h[:self._rows]
        if self._proves_empty(self._certificate, h):
            self.multipliers = None
            return None, "PRIMAL_INFEASIBLE_CERTIFIED", False, 0
        if self._T is not None:
            c = self._T.T @ c
        if self._first:
            # one-sided G y <= h goes in as h_u (h_l left unset)
            self.solver.setup(np.asfortranarray(self._H), c.copy(), None, None,
                              np.asfortranarray(self._G), None, h.copy(), self._lo.copy(),
                              self._hi.copy())
            self._first = False
        else:
            self.solver.update(c=c, h_u=h)
        status = self.solver.solve()
        ok = status == self._piqp.PIQP_SOLVED
        res = self.solver.result
        self.multipliers = np.array(res.z_u) if ok else None
        if status == self._piqp.PIQP_PRIMAL_INFEASIBLE:
            certificate = self._certificate_for(np.maximum(np.array(res.z_u), 0.0))
            if self._proves_empty(certificate, h):   # else keep the one held before
                self._certificate = certificate
        x = None
        self.polished = False
        if ok:
            x = np.array(res.x)
            polished = self._polish(c, h, x, res)
            if polished is not None:
                x, self.multipliers = polished
                self.polished = True
            if self._T is not None:
                x = self._T @ x
        return x, str(status).split(".")[-1], ok, int(res.info.iter)

    def _polish(self, c, h, z, res, corrections: int = 3):
        """The exact optimum on the active set of piqp's solution ``z`` and the row
        multipliers, or None (class docstring)."""
        H, G, lo, hi = self._H, self._G, self._lo, self._hi
        active = np.array(res.z_u) > h - G @ z
        at_lo = np.array(res.z_bl) > z - lo
        at_hi = np.array(res.z_bu) > hi - z
        if self.split:  # of each pair (p_i, n_i) the smaller is 0 at the optimum
            nv = z.size // 2
            p, n = z[:nv], z[nv:]
            at_lo |= np.concatenate([p <= n, n < p])
        at_hi &= ~at_lo
        tol = 1e-9 * max(1.0, float(np.max(np.abs(h))))
        gesv = self._gesv
        for _ in range(corrections + 1):
            fi = np.flatnonzero(~(at_lo | at_hi))
            ai = np.flatnonzero(active)
            nf = fi.size
            fixed = np.where(at_lo, lo, np.where(at_hi, hi, 0.0))   # 0 on the free ones
            H_f = H.take(fi, axis=0)
            G_a = G.take(ai, axis=0)
            G_af = G_a.take(fi, axis=1)
            kkt = np.zeros((nf + ai.size, nf + ai.size))
            kkt[:nf, :nf] = H_f.take(fi, axis=1)
            kkt[:nf, nf:] = G_af.T
            kkt[nf:, :nf] = G_af
            rhs = np.concatenate([-c.take(fi), h.take(ai)])
            if fixed.any():
                rhs[:nf] -= H_f @ fixed
                rhs[nf:] -= G_a @ fixed
            _lu, _piv, sol, info = gesv(kkt, rhs)
            if info != 0:  # dependent active rows: keep piqp's
                return None
            zf = fixed
            zf[fi] = sol[:nf]
            lam = np.zeros(h.size)
            lam[ai] = sol[nf:]
            grad = H @ zf + c + G.T @ lam   # the bounds' multipliers: -grad at lo, grad at hi
            wrong_row = lam < -tol
            wrong_lo, wrong_hi = at_lo & (grad < -tol), at_hi & (grad > tol)
            over_row = G @ zf > h + tol
            over_lo, over_hi = zf < lo - tol, zf > hi + tol
            if not (wrong_row.any() or wrong_lo.any() or wrong_hi.any() or over_row.any()
                    or over_lo.any() or over_hi.any()):
                return zf, lam
            active = (active & ~wrong_row) | over_row
            at_lo = (at_lo & ~wrong_lo) | over_lo
            at_hi = (at_hi & ~wrong_hi) | over_hi
        return None


class _DaqpBackend:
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


class SoftLoopQP:
    """The exact-penalty soft QP of a loop (module docstring).

    Parameters
    ----------
    design : LoopDesign-like
        The hard QP's arrays and ``info["row_kinds"]``.
    penalty : float
        mu, in the hard QP's scaled cost units (:func:`estimate_multiplier_bound`).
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


#: QP backends by name (as qpsolvers registers its solvers): a factory of a LoopQP.
_REGISTRY: dict[str, Callable[[LoopQP], QPBackend]] = {"piqp": _PiqpBackend,
                                                        "daqp": _DaqpBackend}
#: Names of the registered backends, the default (piqp) first.
BACKENDS: tuple = tuple(_REGISTRY)


def register_backend(name: str, factory: Callable[[LoopQP], QPBackend]) -> None:
    """Make ``factory(loop_qp)`` available as backend ``name`` (e.g. a test double)."""
    global BACKENDS
    _REGISTRY[name] = factory
    BACKENDS = tuple(_REGISTRY)


def make_backend(name: str, qp: LoopQP) -> QPBackend:
    """A backend by name (:data:`BACKENDS`)."""
    try:
        factory = _REGISTRY[name]
    except KeyError:
        raise ValueError(f"unknown QP backend {name!r}; expected one of {BACKENDS}") from None
    return factory(qp)
