"""Expected-cost matrices: the expected Lyapunov solution and the SMPC cost matrix S.

With q i.i.d. per step and A(q), B(q) trilinear in the grid models (weights lambda(q)),
every expectation of a quadratic in (A, B) is exact through the weight gram
M = E[lambda lambda'] (:meth:`UncertainModel.gram`):

    E[F(q)' X F(q)] = sum_{g,h} M_gh F_g' X F_h     for F affine in (A, B).
"""

from __future__ import annotations

import numpy as np

__all__ = ["expected_lyapunov", "lyapunov_residuals", "prediction_matrices", "expected_cost_matrix"]


def _expect_quadratic(F: np.ndarray, X: np.ndarray, M: np.ndarray) -> np.ndarray:
    """sum_{g,h} M_gh F_g' X F_h, F of shape (G, r, c)."""
    XF = np.einsum("ij,hjk->hik", X, F)              # (G, r, c)
    W = np.einsum("gh,hik->gik", M, XF)               # sum_h M_gh X F_h
    out = np.einsum("gji,gjk->ik", F, W)
    return 0.5 * (out + out.T)


def expected_lyapunov(Acl_grid: np.ndarray, M: np.ndarray, Qbar: np.ndarray) -> np.ndarray:
    """P solving the expected Lyapunov equation  P = Qbar + E[A_cl' P A_cl].

    vec(P) = (I - sum_gh M_gh A_cl,h' (x) A_cl,g')^-1 vec(Qbar)  (column-major vec),
    which exists iff the closed loop is mean-square stable.
    """
    n = Qbar.shape[0]
    T = np.zeros((n * n, n * n))
    for g in range(len(Acl_grid)):
        for h in range(len(Acl_grid)):
            if M[g, h] != 0.0:
                # vec(A_g' P A_h) = (A_h' kron A_g') vec(P)
                T += M[g, h] * np.kron(Acl_grid[h].T, Acl_grid[g].T)
    vecP = np.linalg.solve(np.eye(n * n) - T, Qbar.reshape(-1, order="F"))
    P = vecP.reshape(n, n, order="F")
    return 0.5 * (P + P.T)


def lyapunov_residuals(Acl_grid: np.ndarray, M: np.ndarray, Qbar: np.ndarray, P: np.ndarray
                       ) -> tuple[np.ndarray, float]:
    """Largest eigenvalue of Qbar + A_g' P A_g - P at every grid model, and of
    Qbar + E[A_cl' P A_cl] - P (both must be <= 0 for the terminal-cost inequality)."""
    vert = np.array([np.max(np.linalg.eigvalsh(Qbar + a.T @ P @ a - P)) for a in Acl_grid])
    E = _expect_quadratic(Acl_grid, P, M)
    return vert, float(np.max(np.linalg.eigvalsh(Qbar + E - P)))


def prediction_matrices(n: int, m: int, T: int, l: int) -> np.ndarray:
    """Gamma_l: v_l = Gamma_l v, shape (m, T m) (zero for l >= T)."""
    G = np.zeros((m, T * m))
    if l < T:
        G[:, l * m:(l + 1) * m] = np.eye(m)
    return G


def expected_cost_matrix(A_grid: np.ndarray, B_grid: np.ndarray, M: np.ndarray, K: np.ndarray,
                         Q: np.ndarray, R: np.ndarray, P: np.ndarray, T: int) -> np.ndarray:
    """S with  E[J_T(dx, v)] = z' S z + const,  z = [dx; v].

    Augmented state xi_l = [dx_l; v] evolves as xi_{l+1} = Acal_l(q_l) xi_l + [w_l; 0] with
    Acal_l = [[A_cl(q), B(q) Gamma_l], [0, I]]; the stage cost is xi' C_l xi with
    C_l = E_x' Q E_x + [K, Gamma_l]' R [K, Gamma_l]. Backward:

        S_T = blkdiag(P, 0),   S_l = C_l + E[Acal_l' S_{l+1} Acal_l],   S = S_0.

    Zero-mean w independent of q adds only a constant (no linear term).
    """
    G, n, m = B_grid.shape
    d = n + T * m
    Acl = A_grid + np.einsum("gij,jk->gik", B_grid, K)
    S = np.zeros((d, d))
    S[:n, :n] = P
    for l in range(T - 1, -1, -1):
        Gam = prediction_matrices(n, m, T, l)
        Acal = np.zeros((G, d, d))
        Acal[:, :n, :n] = Acl
        Acal[:, :n, n:] = np.einsum("gij,jk->gik", B_grid, Gam)
        Acal[:, n:, n:] = np.eye(T * m)
        KG = np.hstack([K, Gam])
        C = np.zeros((d, d))
        C[:n, :n] = Q
        C += KG.T @ R @ KG
        S = C + _expect_quadratic(Acal, S, M)
    return 0.5 * (S + S.T)
