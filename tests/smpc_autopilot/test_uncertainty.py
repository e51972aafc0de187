import numpy as np
import pytest

from smpc_autopilot.uncertainty import gram_1d, hat_weights, interpolation_error

from .synthetic_models import synthetic_linearize


def test_weights_are_a_partition_of_unity(rng):
    s = rng.uniform(-1, 1, (1000, 3))
    lam = hat_weights(s, 3)
    assert lam.shape == (1000, 27)
    assert np.all(lam >= 0) and np.allclose(lam.sum(axis=1), 1.0, atol=1e-12)
    assert np.all((lam > 0).sum(axis=1) <= 8)


def test_interpolant_reproduces_grid_and_trilinear_functions(synthetic_models, rng):
    long = synthetic_models[0]
    nodes = np.array(np.meshgrid(*[np.linspace(-1, 1, 3)] * 3, indexing="ij")).reshape(3, -1).T
    A, B = long.matrices(nodes)
    assert np.allclose(A, long.A_grid, atol=1e-14) and np.allclose(B, long.B_grid, atol=1e-14)
    # a trilinear function of s is reproduced exactly
    s = rng.uniform(-1, 1, (50, 3))
    f_grid = (1 + nodes[:, 0]) * (2 - nodes[:, 1]) * (0.5 + nodes[:, 2])
    f = hat_weights(s, 3) @ f_grid
    assert np.allclose(f, (1 + s[:, 0]) * (2 - s[:, 1]) * (0.5 + s[:, 2]), atol=1e-12)


@pytest.mark.slow
def test_gram_matches_monte_carlo(rng):
    m1 = gram_1d(3)
    assert np.isclose(m1.sum(), 1.0)
    assert np.allclose(m1, [[1 / 6, 1 / 12, 0], [1 / 12, 1 / 3, 1 / 12], [0, 1 / 12, 1 / 6]])
    s = rng.uniform(-1, 1, (200_000, 3))
    lam = hat_weights(s, 3)
    mc = lam.T @ lam / len(s)
    exact = np.kron(np.kron(m1, m1), m1)
    assert np.max(np.abs(mc - exact)) < 2e-3


def test_interpolation_error_small_on_synthetic(synthetic_models, rng):
    err = interpolation_error(synthetic_linearize, synthetic_models, 3, rng)
    assert err["points"] == 3
    # measured: a few per cent (the models are smooth in the scales)
    assert err["longitudinal"]["A"] < 0.05 and err["lateral"]["B"] < 0.05
