"""Robustly stabilizing state feedback K by the vertex LMI (Kothare, Balakrishnan, Morari 1996).

For every grid model (A_g, B_g) (the generators of the convex hull containing every A(q), B(q)):

    [ X              (A_g X + B_g Y)'   X Q^1/2   Y' R^1/2 ]
    [ A_g X + B_g Y   X                 0         0        ]
    [ Q^1/2 X         0                 gamma I   0        ]  >= 0,     X >= I,
    [ R^1/2 Y         0                 0         gamma I  ]

minimize gamma; K = Y X^-1 and P = gamma X^-1 satisfy, at every generator and hence (by
convexity of A -> A' P A) for every q in the box and in expectation,

    Q + K' R K + A_cl(q)' P A_cl(q) - P <= 0,   A_cl = A + B K.

The LMI is solved in scaled coordinates (states divided by their constraint box, inputs by
their range) so that Clarabel sees numbers near one; K and P are mapped back to SI.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["RobustGain", "robust_gain", "spectral_radii", "GainDesignError"]


class GainDesignError(RuntimeError):
    """The vertex LMI has no solution (no common quadratic Lyapunov function)."""


@dataclass(frozen=True)
class RobustGain:
    """Result of the vertex LMI.

    Attributes
    ----------
    K : ndarray (m, n)
        Feedback gain, u = K dx, SI.
    P : ndarray (n, n)
        Robust Lyapunov / terminal weight P = gamma X^-1 (SI).
    gamma : float
        LMI objective (scaled coordinates).
    spectral_radii : ndarray (G,)
        rho(A_g + B_g K) at every grid model.
    solver_status : str
    """

    K: np.ndarray
    P: np.ndarray
    gamma: float
    spectral_radii: np.ndarray
    solver_status: str

    @property
    def spectral_radius_max(self) -> float:
        return float(np.max(self.spectral_radii))


def spectral_radii(A_grid: np.ndarray, B_grid: np.ndarray, K: np.ndarray) -> np.ndarray:
    """rho(A_g + B_g K) for every model g."""
    return np.array([np.max(np.abs(np.linalg.eigvals(a + b @ K))) for a, b in zip(A_grid, B_grid)])


def robust_gain(A_grid: np.ndarray, B_grid: np.ndarray, Q: np.ndarray, R: np.ndarray,
                x_scale: np.ndarray, u_scale: np.ndarray,
                u_bound: np.ndarray | None = None) -> RobustGain:
    """Solve the vertex LMI; see the module docstring.

    Parameters
    ----------
    A_grid, B_grid : ndarray (G, n, n), (G, n, m)
    Q, R : ndarray
        Stage weights in SI.
    x_scale, u_scale : ndarray
        Positive scales: x = Dx x_s, u = Du u_s.
    u_bound : ndarray (m,), optional
        If given, also ``[[u_bound_j^2, Y_j], [Y_j', X]] >= 0``: |K_j x| <= u_bound_j (SI) on
        the ellipsoid x_s' X^-1 x_s <= 1, which contains the unit ball of the scaled states
        (X >= I), i.e. the feedback stays within the input range near the state box.
    """
    import cvxpy as cp

    n, m = B_grid.shape[1], B_grid.shape[2]
    Dx, Du = np.diag(x_scale), np.diag(u_scale)
    Dxi, Dui = np.diag(1.0 / x_scale), np.diag(1.0 / u_scale)
    # scaled model: x_s+ = Dx^-1 A Dx x_s + Dx^-1 B Du u_s; weights Dx Q Dx, Du R Du
    As = [Dxi @ a @ Dx for a in A_grid]
    Bs = [Dxi @ b @ Du for b in B_grid]
    Qs = Dx @ Q @ Dx
    Rs = Du @ R @ Du
    wscale = max(np.max(np.abs(Qs)), np.max(np.abs(Rs)))
    Qs, Rs = Qs / wscale, Rs / wscale
    Qh = np.linalg.cholesky(Qs + 1e-14 * np.eye(n)).T
    Rh = np.linalg.cholesky(Rs + 1e-14 * np.eye(m)).T

    X = cp.Variable((n, n), symmetric=True)
    Y = cp.Variable((m, n))
    gam = cp.Variable()
    cons = [X >> np.eye(n)]
    for a, b in zip(As, Bs):
        AXBY = a @ X + b @ Y
        M = cp.bmat([
            [X, AXBY.T, X @ Qh.T, Y.T @ Rh.T],
            [AXBY, X, np.zeros((n, n)), np.zeros((n, m))],
            [Qh @ X, np.zeros((n, n)), gam * np.eye(n), np.zeros((n, m))],
            [Rh @ Y, np.zeros((m, n)), np.zeros((m, n)), gam * np.eye(m)],
        ])
        cons.append(0.5 * (M + M.T) >> 0)
    if u_bound is not None:
        ub = np.asarray(u_bound, float) / u_scale
        for j in range(m):
            Mj = cp.bmat([[np.array([[ub[j] ** 2]]), Y[j:j + 1, :]], [Y[j:j + 1, :].T, X]])
            cons.append(0.5 * (Mj + Mj.T) >> 0)
    prob = cp.Problem(cp.Minimize(gam), cons)
    try:
        prob.solve(solver=cp.CLARABEL)
    except cp.error.SolverError as exc:
        raise GainDesignError(f"vertex LMI: solver failed ({exc})") from None
    if prob.status not in ("optimal", "optimal_inaccurate") or X.value is None:
        raise GainDesignError(f"vertex LMI: {prob.status} (no common quadratic Lyapunov function "
                              "over the uncertainty box)")
    Xv = 0.5 * (X.value + X.value.T)
    Ks = Y.value @ np.linalg.inv(Xv)
    Ps = float(gam.value) * np.linalg.inv(Xv) * wscale
    K = Du @ Ks @ Dxi
    P = Dxi @ Ps @ Dxi
    P = 0.5 * (P + P.T)
    rho = spectral_radii(A_grid, B_grid, K)
    return RobustGain(K=K, P=P, gamma=float(gam.value), spectral_radii=rho,
                      solver_status=str(prob.status))
