"""A robust positively invariant ellipsoid for the terminal controller, by LMI: a sufficient
certificate of how large a state box recursive feasibility needs.

For the closed loop ``dx+ = (A_g + B_g K) dx + w`` over every grid model g and the noise box
``W = {|w| <= d}``, the ellipsoid ``E = {x : x' Q^-1 x <= 1}`` is robustly invariant
(``A_cl,g E + W`` inside ``E`` for every g, hence, E being convex, for every model in their
convex hull, fixed or switching from step to step) if for some contraction
``lambda in (0, 1)`` and every g and every vertex w of W

.. math::

    \\begin{bmatrix} \\lambda Q & 0 & (A_g Q + B_g Y)' \\\\ 0 & 1 - \\lambda & w' \\\\
    A_g Q + B_g Y & w & Q \\end{bmatrix} \\succeq 0, \\qquad Y = K Q

(the S-procedure on ``x' Q^-1 x <= 1`` implying ``(A x + w)' Q^-1 (A x + w) <= 1``, after a
Schur complement and a congruence; the vertices w and -w give the same condition, so half
of them are taken). With K given, Y is fixed by Q; left free, the LMI designs K as well
(``K = Y Q^-1``). The ellipsoid stays inside the box scaled by s (``Q_jj <= s^2 b_j^2`` for
the scaled states, ``<= b_j^2`` for the others) and the inputs inside their margins
(``[[m_j^2, Y_j], [Y_j', Q]] >= 0``: ``|K_j x| <= m_j`` on E). For each lambda the smallest
``s^2`` is a semidefinite program (cvxpy, Clarabel; lambda a parameter, so the problem is
compiled once); lambda is swept on a grid and refined by golden section.

A certificate at scale s proves that a terminal set robustly invariant under that K fits
the box widened s times (the LMIs are solved with a small margin and checked again in numpy
at the solution); none found on the contraction grid proves nothing (an ellipsoid is one shape among
many: the polytopic maximal RPI set of :mod:`smpc_autopilot.invariant` is the largest
one), so s is an upper bound on the widening a certificate needs, and the minimal-RPI
reach (:func:`~smpc_autopilot.invariant.rpi_reach_over_box`) a lower bound for a given K.
"""

from __future__ import annotations

import itertools
import math
import warnings
from dataclasses import dataclass

import numpy as np

__all__ = ["EllipsoidCertificate", "invariant_ellipsoid", "invariance_violation"]

#: Contractions swept before the golden-section refinement, as ``1 - lambda`` on a geometric
#: grid (the best lambda of a lightly damped loop sits close to 1): over (0.0001, 0.99) when
#: the LMI designs K, over ``(1e-3, 0.98) (1 - rho^2)`` for a given K (lambda must exceed
#: its closed loops' largest squared spectral radius rho^2).
_GRID_POINTS = 28
_REFINEMENTS = 10
#: Each LMI is asked to hold with this margin (box-scaled units), and is checked again in
#: numpy at the solution (its smallest eigenvalue at least 0): a certificate does not rest
#: on the solver's tolerance.
_LMI_MARGIN = 1e-7


@dataclass(frozen=True)
class EllipsoidCertificate:
    """The smallest box widening found with a robustly invariant ellipsoid.

    Attributes
    ----------
    found : bool
        Whether any contraction of the sweep gave an ellipsoid.
    scale : float
        s: the ellipsoid fits the box with the scaled states' half-widths times s (inf when
        none was found).
    contraction : float
        The lambda of the certificate (nan when none).
    Q : ndarray (n, n)
        The ellipsoid ``{x : x' Q^-1 x <= 1}``, SI (NaN when none).
    K : ndarray (m, n)
        The gain it is invariant under, SI (the given one, or the LMI's).
    half_width_over_box : ndarray (n,)
        ``sqrt(Q_jj) / b_j`` per state.
    solves : int
        Semidefinite programs solved.
    lmi_min_eigenvalue : float
        The smallest eigenvalue of every LMI at the certificate, computed again in numpy
        (box-scaled; at least 0; nan when none).
    """

    found: bool
    scale: float
    contraction: float
    Q: np.ndarray
    K: np.ndarray
    half_width_over_box: np.ndarray
    solves: int
    lmi_min_eigenvalue: float


class _EllipsoidLMI:
    """The box-scaled LMIs of the module docstring as one cvxpy problem (lambda a parameter,
    compiled once), solved per contraction and remembered (:meth:`at`).

    States are scaled by the box and inputs by their margins (every number near one for
    Clarabel): ``S = diag(b)``, ``U = diag(m)``."""

    def __init__(self, A_grid, B_grid, noise, box, margin, K, scaled: set):
        import cvxpy as cp

        self._cp = cp
        n, m = A_grid.shape[1], B_grid.shape[2]
        self.n, self.m = n, m
        S, U = np.diag(box), np.diag(margin)
        self.S, self.U = S, U
        As = [np.linalg.solve(S, a) @ S for a in A_grid]
        Bs = [np.linalg.solve(S, b) @ U for b in B_grid]
        self.As, self.Bs = As, Bs
        d = noise / box
        Q = cp.Variable((n, n), symmetric=True)
        Ks = None if K is None else np.linalg.solve(U, np.asarray(K, float)) @ S
        Y = cp.Variable((m, n)) if Ks is None else Ks @ Q
        sigma = cp.Variable(nonneg=True)
        lam = cp.Parameter(nonneg=True)
        one_minus = cp.reshape(1 - lam, (1, 1), order="C")
        vertices = [d * np.array((1.0,) + signs) for signs in itertools.product((1.0, -1.0),
                                                                                  repeat=n - 1)]
        self.vertices = vertices
        cons = []
        for a, b in zip(As, Bs):
            M = a @ Q + b @ Y
            for w in vertices:
                L = cp.bmat([[lam * Q, np.zeros((n, 1)), M.T],
                             [np.zeros((1, n)), one_minus, w[None, :]],
                             [M, w[:, None], Q]])
                cons.append(0.5 * (L + L.T) >> _LMI_MARGIN * np.eye(2 * n + 1))
        cons += [Q[j, j] <= (sigma if j in scaled else 1.0) for j in range(n)]
        for j in range(m):
            row = Y[j:j + 1, :]
            Mj = cp.bmat([[np.ones((1, 1)), row], [row.T, Q]])
            cons.append(0.5 * (Mj + Mj.T) >> _LMI_MARGIN * np.eye(n + 1))
        self.problem = cp.Problem(cp.Minimize(sigma), cons)
        self.Q, self.Y, self.Ks, self.sigma, self.lam = Q, Y, Ks, sigma, lam
        #: by 1 - lambda: (s^2 or inf, Q, Y, the LMIs' smallest eigenvalue), box-scaled
        self.solved: dict[float, tuple[float, np.ndarray, np.ndarray, float]] = {}

    def smallest_eigenvalue(self, q, y, lam_value):
        """The LMIs at the solution, in numpy."""
        n, m = self.n, self.m
        low = math.inf
        for a, b in zip(self.As, self.Bs):
            mq = a @ q + b @ y
            for w in self.vertices:
                L = np.block([[lam_value * q, np.zeros((n, 1)), mq.T],
                              [np.zeros((1, n)), np.array([[1.0 - lam_value]]), w[None, :]],
                              [mq, w[:, None], q]])
                low = min(low, float(np.linalg.eigvalsh(0.5 * (L + L.T))[0]))
        for j in range(m):
            Mj = np.block([[np.ones((1, 1)), y[j:j + 1, :]], [y[j:j + 1, :].T, q]])
            low = min(low, float(np.linalg.eigvalsh(0.5 * (Mj + Mj.T))[0]))
        return low

    def at(self, one_minus_lambda: float) -> float:
        """The smallest s^2 at ``lambda = 1 - one_minus_lambda`` (inf: none certified)."""
        cp, solved, problem, Q = self._cp, self.solved, self.problem, self.Q
        key = float(one_minus_lambda)
        if key not in solved:
            self.lam.value = 1.0 - key
            try:
                with warnings.catch_warnings():  # an inaccurate solve counts as none, below
                    warnings.simplefilter("ignore", UserWarning)
                    problem.solve(solver=cp.CLARABEL)
                ok = problem.status == "optimal" and Q.value is not None
            except cp.error.SolverError:   # Clarabel gives up on an infeasible lambda
                ok = False
            if ok:
                q = 0.5 * (Q.value + Q.value.T)
                y = np.asarray(self.Y.value if self.Ks is None else self.Ks @ q)
                low = self.smallest_eigenvalue(q, y, 1.0 - key)
                ok = low >= 0.0
            solved[key] = ((float(self.sigma.value), q, y, low) if ok
                           else (math.inf, None, None, math.nan))
        return solved[key][0]


def _checked_inputs(A_grid, B_grid, noise, box, input_margin, scaled_states):
    """The arrays as floats and the set of scaled states, or ValueError."""
    A_grid, B_grid = np.asarray(A_grid, float), np.asarray(B_grid, float)
    box, noise = np.asarray(box, float), np.asarray(noise, float)
    margin = np.asarray(input_margin, float)
    n = A_grid.shape[1]
    if np.any(box <= 0) or np.any(margin <= 0) or np.any(noise <= 0):
        raise ValueError("box, input margins and noise half-widths must be positive")
    scaled = set(range(n) if scaled_states is None else (int(j) for j in scaled_states))
    if not scaled or not scaled <= set(range(n)):
        raise ValueError(f"scaled_states: expected state indices in 0..{n - 1}, got "
                         f"{sorted(scaled)}")
    return A_grid, B_grid, noise, box, margin, scaled


def _golden_section(lmi: _EllipsoidLMI, grid: np.ndarray) -> None:
    """The sweep over ``grid`` (values of 1 - lambda), then golden section on
    log(1 - lambda) between the best grid point's neighbours; results in ``lmi.solved``."""
    values = [lmi.at(x) for x in grid]
    best = int(np.argmin(values))
    if np.isfinite(values[best]):
        logs = np.log(grid)
        lo, hi = logs[min(best + 1, len(logs) - 1)], logs[max(best - 1, 0)]
        g = (math.sqrt(5.0) - 1.0) / 2.0
        c, e = hi - g * (hi - lo), lo + g * (hi - lo)
        for _ in range(_REFINEMENTS):
            if lmi.at(math.exp(c)) <= lmi.at(math.exp(e)):
                hi, e = e, c
                c = hi - g * (hi - lo)
            else:
                lo, c = c, e
                e = lo + g * (hi - lo)


def invariant_ellipsoid(A_grid, B_grid, noise, box, input_margin, K=None,
                        scaled_states=None) -> EllipsoidCertificate:
    """The smallest box scale with a robustly invariant ellipsoid (module docstring).

    Parameters
    ----------
    A_grid, B_grid : ndarray (G, n, n), (G, n, m)
        The grid models.
    noise : ndarray (n,)
        Half-widths d of W, SI.
    box : ndarray (n,)
        State box half-widths b, SI.
    input_margin : ndarray (m,)
        Half-widths m of the inputs' room about the trim, SI.
    K : ndarray (m, n), optional
        The gain; None designs it with the ellipsoid.
    scaled_states : sequence of int, optional
        Indices of the states whose box is widened; default all (the others keep theirs).
    """
    A_grid, B_grid, noise, box, margin, scaled = _checked_inputs(
        A_grid, B_grid, noise, box, input_margin, scaled_states)
    n, m = A_grid.shape[1], B_grid.shape[2]
    nan = np.full((n, n), np.nan)
    if K is None:
        grid = np.geomspace(0.99, 1e-4, _GRID_POINTS)
    else:
        rho = float(np.max(np.abs(np.linalg.eigvals(A_grid + B_grid @ np.asarray(K, float)))))
        if rho >= 1.0:     # a closed loop that does not contract has no invariant ellipsoid
            return EllipsoidCertificate(False, math.inf, math.nan, nan, np.asarray(K, float),
                                        np.full(n, np.nan), 0, math.nan)
        grid = np.geomspace(0.98, 1e-3, _GRID_POINTS) * (1.0 - rho ** 2)
    lmi = _EllipsoidLMI(A_grid, B_grid, noise, box, margin, K, scaled)
    _golden_section(lmi, grid)
    solved, S, U = lmi.solved, lmi.S, lmi.U
    key = min(solved, key=lambda k: solved[k][0])
    value, q, y, low = solved[key]
    if not np.isfinite(value):
        gain = np.full((m, n), np.nan) if K is None else np.asarray(K, float)
        return EllipsoidCertificate(False, math.inf, math.nan, nan, gain,
                                    np.full(n, np.nan), len(solved), math.nan)
    gain = U @ (y @ np.linalg.inv(q)) @ np.linalg.inv(S) if K is None else np.asarray(K, float)
    return EllipsoidCertificate(True, math.sqrt(max(value, 0.0)), 1.0 - key, S @ q @ S, gain,
                                np.sqrt(np.diag(q)), len(solved), low)


def invariance_violation(cert: EllipsoidCertificate, A_grid, B_grid, noise,
                         directions: int = 2000, seed: int = 0) -> float:
    """The largest ``(A_cl x + w)' Q^-1 (A_cl x + w) - 1`` over ``directions`` seeded points
    x on the ellipsoid's surface, every grid model and every vertex w of W: a sampled check
    of the certificate (at most about 0 when it holds; not a proof: the LMIs' own smallest
    eigenvalue, ``lmi_min_eigenvalue``, is the certificate).

    Raises
    ------
    ValueError
        For a certificate that was not found (no ellipsoid to check)."""
    if not cert.found:
        raise ValueError("no ellipsoid was found: nothing to check")
    rng = np.random.default_rng(seed)
    q = np.asarray(cert.Q, float)
    n = q.shape[0]
    root = np.linalg.cholesky(q)
    z = rng.standard_normal((directions, n))
    x = (z / np.linalg.norm(z, axis=1, keepdims=True)) @ root.T      # x' Q^-1 x = 1
    qinv = np.linalg.inv(q)
    d = np.asarray(noise, float)
    worst = -math.inf
    for a, b in zip(np.asarray(A_grid, float), np.asarray(B_grid, float)):
        acl = a + b @ cert.K
        nxt = x @ acl.T
        for signs in itertools.product((1.0, -1.0), repeat=n):
            y = nxt + d * np.array(signs)
            worst = max(worst, float(np.max(np.einsum("ij,jk,ik->i", y, qinv, y))) - 1.0)
    return worst
