"""Sampled tightened constraints of the SMPC in z = [dx; v] (v = [v_0 .. v_{T-1}]).

Closed-loop predictions under u_l = K dx_l + v_l for one sample (q^(i), w^(i)):

    Phi0_{l+1} = A_cl(q_l) Phi0_l,              Phi0_0 = I
    Phiv_{l+1} = A_cl(q_l) Phiv_l + B(q_l) Gamma_l,   Phiv_0 = 0
    r_{l+1}    = A_cl(q_l) r_l + w_l,            r_0 = 0          (r_l = Phiw_l w)

so dx_l = [Phi0_l, Phiv_l] z + r_l and u_l = [K Phi0_l, K Phiv_l + Gamma_l] z + K r_l.
Every sample gives, for a constrained row c' (a state, an input or a terminal row),
the two half-spaces

    lo - c' r_l  <=  c' [Phi0_l, Phiv_l] z  <=  hi - c' r_l.

A :class:`SampleGroup` holds the N samples of one (step, row). State rows are imposed at
l = 1 .. T-1, input rows at l = 1 .. T-1 (l = 0 is exact: u_0 = K dx + v_0), the terminal
set X_T = {|dx_k| <= box_k, u_lo <= K dx <= u_hi} at l = T. The first-step robust set D_R
asks dx_1 in a box C for every grid model and every vertex of W (:func:`first_step_robust_rows`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Iterator

import numpy as np

from .cost import prediction_matrices
from .sampling import UncertaintySamples
from .uncertainty import UncertainModel

__all__ = ["ConstraintSpec", "SampleGroup", "sampled_groups", "first_step_input_rows",
           "first_step_robust_rows"]


@dataclass(frozen=True)
class ConstraintSpec:
    """Deviation-coordinate constraints of one loop.

    Attributes
    ----------
    state_box : ndarray (n,)
        |dx_k| <= state_box_k (chance constraints, Table III).
    u_lo, u_hi : ndarray (m,)
        Input limits as deviations from trim: absolute limits minus u_trim (hard).
    noise : ndarray (n,)
        Half-widths of the uniform noise box W.
    """

    state_box: np.ndarray
    u_lo: np.ndarray
    u_hi: np.ndarray
    noise: np.ndarray


@dataclass(frozen=True)
class SampleGroup:
    """N sampled two-sided rows  lo - off_i <= a_i' z <= hi - off_i  of one (step, row).

    Attributes
    ----------
    kind : str
        ``"state"``, ``"input"`` or ``"terminal_state"`` / ``"terminal_input"``.
    step : int
    index : int
        State or input index.
    normals : ndarray (N, n + T m)
    offsets : ndarray (N,)
    lo, hi : float
    """

    kind: str
    step: int
    index: int
    normals: np.ndarray
    offsets: np.ndarray
    lo: float
    hi: float

    def one_sided(self) -> list[tuple[np.ndarray, np.ndarray]]:
        """The group as ``[(A_upper, b_upper), (A_lower, b_lower)]`` with A z <= b."""
        return [(self.normals, self.hi - self.offsets), (-self.normals, -self.lo + self.offsets)]


def sampled_groups(model: UncertainModel, K: np.ndarray, samples: UncertaintySamples,
                   spec: ConstraintSpec, T: int) -> Iterator[SampleGroup]:
    """Propagate all samples through the horizon and yield every sampled group."""
    n, m = model.n, model.m
    N = samples.count
    d = n + T * m
    Phi = np.zeros((N, n, d))       # [Phi0_l, Phiv_l]
    Phi[:, :, :n] = np.eye(n)
    r = np.zeros((N, n))
    for l in range(T):
        A, B = model.matrices(samples.s[:, l, :])
        Acl = A + B @ K
        Gam = prediction_matrices(n, m, T, l)
        nxt = np.matmul(Acl, Phi)
        nxt[:, :, n:] += np.matmul(B, Gam[None, :, :])
        Phi = nxt
        r = np.einsum("nij,nj->ni", Acl, r) + samples.w[:, l, :]
        step = l + 1
        terminal = step == T
        for k in range(n):
            yield SampleGroup(kind="terminal_state" if terminal else "state", step=step, index=k,
                              normals=Phi[:, k, :].copy(), offsets=r[:, k].copy(),
                              lo=-float(spec.state_box[k]), hi=float(spec.state_box[k]))
        KPhi = np.einsum("ij,njk->nik", K, Phi)
        Kr = r @ K.T
        Gs = prediction_matrices(n, m, T, step)
        for j in range(m):
            a = KPhi[:, j, :].copy()
            a[:, n:] += Gs[j]
            yield SampleGroup(kind="terminal_input" if terminal else "input", step=step, index=j,
                              normals=a, offsets=Kr[:, j].copy(),
                              lo=float(spec.u_lo[j]), hi=float(spec.u_hi[j]))


def first_step_input_rows(K: np.ndarray, spec: ConstraintSpec, T: int
                          ) -> tuple[np.ndarray, np.ndarray]:
    """Exact rows of u_0 = K dx + v_0 within [u_lo, u_hi], as (A, b) with A z <= b."""
    m, n = K.shape
    a = np.hstack([K, prediction_matrices(n, m, T, 0)])
    return np.vstack([a, -a]), np.concatenate([spec.u_hi, -spec.u_lo])


def first_step_robust_rows(model: UncertainModel, K: np.ndarray, spec: ConstraintSpec, T: int,
                           scale: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """D_R: |A_cl,g dx + B_g v_0 + w| <= scale * box for every grid model g and every w in W,

    i.e. H (A_cl,g dx + B_g v_0) <= scale * box - d with H = [I; -I]. The target set
    C = {|dx| <= scale * box} is chosen by the design so that the whole QP is feasible on
    C (:func:`smpc_autopilot.feasibility.certify_first_step_set`): then every feasible step lands
    in C and the next QP is feasible again (recursive feasibility). Because A(q), B(q) lie in
    the convex hull of the grid models and the rows are affine in (A, B), they hold for every
    q in the box. Returns (A, b) with A z <= b.
    """
    n, m = model.n, model.m
    H = np.vstack([np.eye(n), -np.eye(n)])
    h = np.concatenate([scale * spec.state_box, scale * spec.state_box])
    h = h - np.abs(H) @ spec.noise
    rows, rhs = [], []
    G0 = prediction_matrices(n, m, T, 0)
    for a, b in zip(model.A_grid, model.B_grid):
        acl = a + b @ K
        rows.append(np.hstack([H @ acl, H @ b @ G0]))
        rhs.append(h)
    return np.vstack(rows), np.concatenate(rhs)
