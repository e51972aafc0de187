"""The piqp backend of the loop QP: piqp's dense interior-point solver, its split of the
|v| <= t rows into bounds, a kept Farkas certificate and the active-set polish
(:class:`PiqpBackend`). The default backend.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from .loop_qp import LoopQP

__all__ = ["PIQP_EPS_ABS", "PiqpBackend"]

#: piqp's absolute tolerance (relative: a tenth of it). A solved QP is polished on its
#: active set afterwards (:class:`PiqpBackend`), so piqp only has to find that set: at 1e-8
#: the polish served every constrained QP of a 60 s paddy flight at horizons 15 and 3 (the
#: result DAQP's to 1e-11) with one interior-point iteration fewer than at 1e-9; at 1e-7 it
#: failed on 2 of 597 and left those 1.2e-5 from the optimum. Without the polish 1e-9 kept
#: the first-step input within 7e-5 of a 1e-11 solve, a tenth of a 1 us servo step
#: (``scripts/benchmark.py --only smpc``: ``max_abs_v0_difference_to_tight``).
PIQP_EPS_ABS = 1e-8


class PiqpBackend:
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
