import numpy as np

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
