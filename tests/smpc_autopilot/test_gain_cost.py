import numpy as np
import pytest

from smpc_autopilot.cost import expected_cost_matrix, expected_lyapunov, lyapunov_residuals
from smpc_autopilot.design import loop_limits
from smpc_autopilot.gain import robust_gain, spectral_radii
from smpc_autopilot.settings import SMPCSettings


@pytest.fixture(scope="module")
def gains(synthetic_models):
    s = SMPCSettings()
    out = {}
    for mdl in synthetic_models:
        Q, R, box, _, umin, umax = loop_limits(s, mdl.name)
        lo, hi = umin - mdl.u_trim, umax - mdl.u_trim
        out[mdl.name] = (mdl, Q, R, robust_gain(mdl.A_grid, mdl.B_grid, Q, R, box, hi - lo,
                                                 u_bound=np.minimum(-lo, hi)))
    return out


@pytest.mark.parametrize("loop", ["longitudinal", "lateral"])
def test_K_stabilizes_every_vertex_and_random_points(gains, loop, rng):
    mdl, Q, R, g = gains[loop]
    assert np.all(g.spectral_radii < 1.0)
    A, B = mdl.matrices(rng.uniform(-1, 1, (300, 3)))
    assert np.all(spectral_radii(A, B, g.K) < 1.0)


def test_nominal_lqr_is_not_the_check(gains):
    # the vertex check is about every grid model, not just the centre
    mdl, Q, R, g = gains["longitudinal"]
    assert len(g.spectral_radii) == 27


@pytest.mark.parametrize("loop", ["longitudinal", "lateral"])
def test_P_satisfies_the_inequality_at_vertices_and_in_expectation(gains, loop):
    mdl, Q, R, g = gains[loop]
    Acl = mdl.A_grid + np.einsum("gij,jk->gik", mdl.B_grid, g.K)
    Qbar = Q + g.K.T @ R @ g.K
    vert, expct = lyapunov_residuals(Acl, mdl.gram(), Qbar, g.P)
    scale = np.max(np.abs(g.P))
    assert np.all(vert <= 1e-6 * scale) and expct <= 1e-6 * scale
    # the expected-Lyapunov solution solves its equation, and the robust P dominates it
    Pe = expected_lyapunov(Acl, mdl.gram(), Qbar)
    _, res = lyapunov_residuals(Acl, mdl.gram(), Qbar, Pe)
    assert abs(res) <= 1e-8 * np.max(np.abs(Pe))
    assert np.min(np.linalg.eigvalsh(g.P - Pe)) >= -1e-6 * scale


def test_expected_lyapunov_scalar_closed_form():
    # a_cl in {0.5, 0.9} with probability 1/2: P = q / (1 - E[a^2])
    Acl = np.array([[[0.5]], [[0.9]]])
    M = np.diag([0.5, 0.5])
    P = expected_lyapunov(Acl, M, np.array([[2.0]]))
    assert np.isclose(P[0, 0], 2.0 / (1 - 0.5 * (0.25 + 0.81)), rtol=1e-12)


@pytest.mark.slow
def test_S_against_monte_carlo(synthetic_models, rng):
    mdl = synthetic_models[1]
    s = SMPCSettings()
    Q, R, box, noise, umin, umax = loop_limits(s, mdl.name)
    g = robust_gain(mdl.A_grid, mdl.B_grid, Q, R, box, np.array([0.4]))
    T = 4
    S = expected_cost_matrix(mdl.A_grid, mdl.B_grid, mdl.gram(), g.K, Q, R, g.P, T)
    n, m = mdl.n, mdl.m
    z = np.concatenate([0.5 * box, [0.05, -0.03, 0.02, 0.0]])
    N = 40_000
    sq = rng.uniform(-1, 1, (N, T, 3))
    w = rng.uniform(-1, 1, (N, T, n)) * noise * 0.05

    def cost(zz, ww):
        dx = np.repeat(zz[None, :n], N, 0)
        v = zz[n:].reshape(T, m)
        J = np.zeros(N)
        for l in range(T):
            u = dx @ g.K.T + v[l]
            J += np.einsum("ni,ij,nj->n", dx, Q, dx) + np.einsum("ni,ij,nj->n", u, R, u)
            A, B = mdl.matrices(sq[:, l, :])
            dx = np.einsum("nij,nj->ni", A, dx) + np.einsum("nij,nj->ni", B, u) + ww[:, l, :]
        return J + np.einsum("ni,ij,nj->n", dx, g.P, dx)

    # common random numbers: E[J(z) - J(0)] = z' S z (the noise constant cancels)
    diff = cost(z, w) - cost(np.zeros_like(z), w)
    mean, se = diff.mean(), diff.std(ddof=1) / np.sqrt(N)
    assert abs(mean - z @ S @ z) < 4 * se + 1e-9 * abs(mean)
