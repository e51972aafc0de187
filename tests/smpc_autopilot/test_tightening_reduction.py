import numpy as np
import pytest

from smpc_autopilot.design import loop_limits
from smpc_autopilot.gain import robust_gain
from smpc_autopilot.reduction import (compress, nonredundant_lower_bound, partition_cells,
                                      remove_redundant, trivially_redundant)
from smpc_autopilot.sampling import draw_samples
from smpc_autopilot.settings import SMPCSettings
from smpc_autopilot.tightening import ConstraintSpec, first_step_robust_rows, sampled_groups


@pytest.fixture(scope="module")
def setup(synthetic_models):
    mdl = synthetic_models[0]
    s = SMPCSettings()
    Q, R, box, noise, umin, umax = loop_limits(s, mdl.name)
    lo, hi = umin - mdl.u_trim, umax - mdl.u_trim
    g = robust_gain(mdl.A_grid, mdl.B_grid, Q, R, box, hi - lo, u_bound=np.minimum(-lo, hi))
    spec = ConstraintSpec(box, lo, hi, noise * 0.05)
    return mdl, g.K, spec


def test_prediction_matrices_match_direct_simulation(setup, rng):
    mdl, K, spec = setup
    T = 5
    smp = draw_samples(rng, 3, T, spec.noise)
    n, m = mdl.n, mdl.m
    z = np.concatenate([rng.uniform(-1, 1, n) * spec.state_box, rng.uniform(-0.05, 0.05, T * m)])
    groups = [g for g in sampled_groups(mdl, K, smp, spec, T) if g.kind.endswith("state")]
    for i in range(3):
        dx = z[:n].copy()
        for l in range(T):
            A, B = mdl.matrices(smp.s[i:i + 1, l, :])
            u = K @ dx + z[n + l * m:n + (l + 1) * m]
            dx = A[0] @ dx + B[0] @ u + smp.w[i, l]
            for gr in groups:
                if gr.step == l + 1:
                    pred = gr.normals[i] @ z + gr.offsets[i]
                    assert np.isclose(pred, dx[gr.index], atol=1e-12)


def _group(setup, rng, N=300, T=3, step=2, index=4):
    mdl, K, spec = setup
    smp = draw_samples(rng, N, T, spec.noise)
    for g in sampled_groups(mdl, K, smp, spec, T):
        if g.kind.endswith("state") and g.step == step and g.index == index:
            return mdl, g
    raise AssertionError


@pytest.mark.slow
def test_exact_reduction_accepts_and_rejects_the_same_points(setup, rng):
    mdl, g = _group(setup, rng)
    n = mdl.n
    d = n + g.step * mdl.m
    A, b = g.one_sided()[0]
    A = A[:, :d]
    lo = np.concatenate([-3 * setup[2].state_box, -np.full(d - n, 0.5)])
    hi = -lo
    keep = remove_redundant(A, b, lo, hi)
    assert 0 < len(keep) < len(b)
    pts = lo + (hi - lo) * rng.uniform(0, 1, (20_000, d))
    full = np.all(pts @ A.T <= b, axis=1)
    red = np.all(pts @ A[keep].T <= b[keep], axis=1)
    assert 0.02 < full.mean() < 0.98          # the test points straddle the boundary
    assert np.array_equal(full, red)
    assert nonredundant_lower_bound(A, b, lo, hi, 500, rng) <= len(keep)


def test_exact_reduction_on_a_known_polytope(rng):
    # the unit square's 4 facets plus 50 redundant rows (shifted copies and rotations inside)
    A = [[1, 0], [-1, 0], [0, 1], [0, -1]]
    b = [1, 1, 1, 1]
    for k in range(50):
        t = rng.uniform(0, 2 * np.pi)
        A.append([np.cos(t), np.sin(t)])
        b.append(1.5)
    keep = remove_redundant(np.array(A, float), np.array(b, float), -np.full(2, 5.0), np.full(2, 5.0))
    assert list(keep) == [0, 1, 2, 3]
    assert trivially_redundant(np.array([[1.0, 1.0]]), np.array([10.0]), -np.ones(2), np.ones(2))[0]


@pytest.mark.slow
def test_compression_is_an_inner_approximation(setup, rng):
    mdl, g = _group(setup, rng, N=2000, T=4, step=4, index=0)
    n = mdl.n
    for A, b in g.one_sided():
        c = compress(A, b, n)
        pts = np.concatenate([rng.uniform(-1, 1, (50_000, n)) * setup[2].state_box * 0.3,
                              rng.uniform(-0.1, 0.1, (50_000, A.shape[1] - n))], axis=1)
        inner = pts @ c.a + np.abs(pts[:, :n]) @ c.dabs_x + np.abs(pts[:, n:]) @ c.dabs_v <= c.beta
        full = np.all(pts @ A.T <= b, axis=1)
        assert inner.any()
        assert not np.any(inner & ~full)       # never accepts a point the sampled set rejects


def test_first_step_robust_rows_hold_for_interpolated_models(setup, rng):
    mdl, K, spec = setup
    T = 3
    AR, bR = first_step_robust_rows(mdl, K, spec, T)
    n, m = mdl.n, mdl.m
    # find a point satisfying the D_R rows, then check random q and w keep dx_1 in the box
    from scipy.optimize import linprog
    res = linprog(np.zeros(n + m), A_ub=AR[:, :n + m], b_ub=bR,
                  bounds=[(-b * 0.2, b * 0.2) for b in spec.state_box] + [(-0.3, 0.3)] * m,
                  method="highs")
    assert res.status == 0
    dx, v0 = res.x[:n], res.x[n:]
    A, B = mdl.matrices(rng.uniform(-1, 1, (2000, 3)))
    w = rng.uniform(-1, 1, (2000, n)) * spec.noise
    nxt = np.einsum("nij,j->ni", A + B @ K, dx) + B @ v0 + w
    assert np.all(np.abs(nxt) <= spec.state_box + 1e-12)


@pytest.mark.parametrize("cells", [1, 3, 8])
def test_partitioned_compression_implies_every_sampled_row(setup, rng, cells):
    mdl, g = _group(setup, rng, N=400)
    n = mdl.n
    parts = partition_cells(g.normals, np.ones(g.normals.shape[1]), cells)
    assert len(parts) == cells
    assert np.array_equal(np.sort(np.concatenate(parts)), np.arange(400))   # a partition
    A, b = g.one_sided()[0]
    rows = [compress(A[idx], b[idx], n) for idx in parts]
    hits = 0
    for _ in range(2000):
        z = rng.uniform(-1, 1, A.shape[1]) * 0.5
        ok = all(r.a @ z + r.dabs_x @ np.abs(z[:n]) + r.dabs_v @ np.abs(z[n:]) <= r.beta
                 for r in rows)
        if ok:
            hits += 1
            assert np.all(A @ z <= b + 1e-12)      # inside every sampled half-space
    assert hits > 0
