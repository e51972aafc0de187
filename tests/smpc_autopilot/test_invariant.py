import numpy as np
import pytest

from smpc_autopilot.invariant import maximal_rpi

X1 = (np.array([[1.0], [-1.0]]), np.array([1.0, 1.0]))


def test_contractive_enough_scalar_system_keeps_the_whole_interval():
    # x+ = a x + w, a in {0.5, -0.9}, |w| <= 0.05: 0.9 * 1 + 0.05 <= 1, so X itself is RPI
    O = maximal_rpi(np.array([[[0.5]], [[-0.9]]]), *X1, np.array([0.05]), np.array([1.0]))
    assert O.converged and not O.empty
    assert O.contains(np.array([0.999])) and O.contains(np.array([-0.999]))


def test_noise_larger_than_the_minimal_invariant_set_empties_it():
    # the minimal RPI set of |a| = 0.9, d = 0.2 is |x| <= 0.2 / 0.1 = 2 > 1: nothing fits
    O = maximal_rpi(np.array([[[0.5]], [[-0.9]]]), *X1, np.array([0.2]), np.array([1.0]))
    assert O.empty and not O.converged


def test_maximal_rpi_of_a_switched_rotation_is_invariant(rng):
    def rot(t, r):
        return r * np.array([[np.cos(t), -np.sin(t)], [np.sin(t), np.cos(t)]])
    A = np.array([rot(0.3, 0.9), rot(-0.5, 0.85)])
    H = np.vstack([np.eye(2), -np.eye(2)])
    h = np.ones(4)
    d = np.array([0.02, 0.02])
    O = maximal_rpi(A, H, h, d, np.ones(2))
    assert O.converged and not O.empty and len(O.h) > 4     # cut below the box
    for _ in range(500):          # every point inside stays inside for every model and w
        x = rng.uniform(-1, 1, 2)
        if O.contains(x):
            for a in A:
                for w in ([d[0], d[1]], [-d[0], d[1]], [d[0], -d[1]], [-d[0], -d[1]]):
                    assert O.contains(a @ x + np.array(w), tol=1e-6)


def test_minimal_rpi_extent_of_a_scalar_and_a_rotation():
    from smpc_autopilot.invariant import minimal_rpi_extent

    # x+ = 0.5 x + w, |w| <= 0.1: F = [-0.2, 0.2]
    assert np.isclose(minimal_rpi_extent(np.array([[0.5]]), np.array([0.1]))[0], 0.2)
    assert np.isinf(minimal_rpi_extent(np.array([[1.0]]), np.array([0.1]))[0])
    # the extent bounds every reachable |x| (a sampled worst-case sequence stays inside)
    A = 0.9 * np.array([[np.cos(0.4), -np.sin(0.4)], [np.sin(0.4), np.cos(0.4)]])
    d = np.array([0.05, 0.02])
    r = minimal_rpi_extent(A, d)
    x = np.zeros(2)
    for k in range(400):
        x = A @ x + d * np.sign(np.sin(0.7 * k + np.arange(2)))
        assert np.all(np.abs(x) <= r + 1e-12)


def test_no_terminal_set_fits_a_box_smaller_than_the_minimal_rpi_set():
    from types import SimpleNamespace

    from smpc_autopilot.invariant import maximal_rpi, terminal_rpi_obstruction

    A = np.array([[[0.8]], [[0.6]]])
    B = np.array([[[1.0]], [[1.0]]])
    loop = SimpleNamespace(K=np.array([[0.0]]), A_grid=A, B_grid=B, states=("x",),
                           state_box=np.array([0.4]), info={"noise_halfwidth_used": [0.1]})
    out = terminal_rpi_obstruction(loop)        # 0.1 / (1 - 0.8) = 0.5 > 0.4
    assert not out["possible"] and np.isclose(out["minimal_rpi_over_box"]["x"], 1.25)
    O = maximal_rpi(A, *X1, np.array([0.1]), np.array([1.0]))   # box 1: it fits
    assert O.converged and not O.empty
    loop.state_box = np.array([1.0])
    assert terminal_rpi_obstruction(loop)["possible"]


@pytest.mark.slow
def test_the_gain_search_finds_the_deadbeat_gain_of_a_scalar_family():
    """x+ = a x + u + w, a in {0.8, 1.0}, |w| <= 0.1, box 1: the reach of u = K x is
    0.1 / (1 - max|a + K|), smallest at K = -0.9 (both models at 0.1): 0.1 / 0.9. With an
    input margin of 0.05 the input's reach |K| r limits it instead, above 1 for every K
    that holds x inside the box."""
    from smpc_autopilot.invariant import (GainSearchSettings, rpi_reach_over_box,
                                         search_rpi_gain)

    A = np.array([[[0.8]], [[1.0]]])
    B = np.array([[[1.0]], [[1.0]]])
    K, reach = search_rpi_gain([[-0.3]], A, B, [0.1], [1.0], [10.0],
                               GainSearchSettings(restarts=2, seed=1))
    assert K[0, 0] == pytest.approx(-0.9, abs=1e-3)
    assert reach == pytest.approx(0.1 / 0.9, rel=1e-3)
    assert rpi_reach_over_box([[-0.3]], A, B, [0.1], [1.0], [10.0]) == pytest.approx(
        0.1 / 0.3, rel=1e-3)
    assert rpi_reach_over_box([[0.5]], A, B, [0.1], [1.0], [10.0]) == float("inf")
    _, starved = search_rpi_gain([[-0.3]], A, B, [0.1], [1.0], [0.05],
                                 GainSearchSettings(restarts=2, seed=1))
    assert starved > 1.0


def test_the_input_reach_is_the_support_of_k_over_the_minimal_set():
    """x+ = [[0.5, 0], [0.5, 0]] x + (w, 0): the minimal RPI set's points are
    (w0 + 0.5 w1 + 0.25 w2 + ..., 0.5 w1 + 0.25 w2 + ...), half-widths (2, 1); K = [1, -1]
    maps them to w0, so the input's reach is 1, not |K| (2, 1) = 3 (B = 0 keeps K out of the
    closed loop)."""
    from smpc_autopilot.invariant import rpi_reach_over_box

    A = np.array([[[0.5, 0.0], [0.5, 0.0]]])
    B = np.zeros((1, 2, 1))
    assert rpi_reach_over_box([[1.0, -1.0]], A, B, [1.0, 0.0], [100.0, 100.0],
                              [1.0]) == pytest.approx(1.0, rel=1e-9)
    assert rpi_reach_over_box([[0.0, 0.0]], A, B, [1.0, 0.0], [1.0, 4.0],
                              [1.0]) == pytest.approx(2.0, rel=1e-9)
