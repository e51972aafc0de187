import math

import numpy as np
import pytest

from smpc_autopilot.sampling import draw_samples, sample_count


def test_paper_sample_counts():
    # the paper's N_tot and the lateral loop's zeta = T m = 15
    assert sample_count(30, 0.05, 1e-3) == 95_472
    assert sample_count(15, 0.05, 1e-3) == 48_145


def test_formula_by_hand_and_monotone():
    z, e, d = 7, 0.1, 1e-2
    by_hand = math.ceil(4.1 / e * (math.log(21.64 / d) + 4.39 * z * math.log2(8 * math.e / e)))
    assert sample_count(z, e, d) == by_hand
    assert sample_count(31, 0.05, 1e-3) > sample_count(30, 0.05, 1e-3)
    assert sample_count(30, 0.04, 1e-3) > sample_count(30, 0.05, 1e-3)
    with pytest.raises(ValueError):
        sample_count(30, 0.95 + 0.1, 1e-3)


def test_draws_in_boxes_and_seeded():
    d = np.array([1.5, 0.01, 0.1])
    a = draw_samples(np.random.default_rng(3), 5000, 4, d)
    b = draw_samples(np.random.default_rng(3), 5000, 4, d)
    assert np.array_equal(a.s, b.s) and np.array_equal(a.w, b.w)
    assert a.s.shape == (5000, 4, 3) and a.w.shape == (5000, 4, 3)
    assert np.all(np.abs(a.s) <= 1) and np.all(np.abs(a.w) <= d)
    # uniform: mean 0, variance d^2/3 (4 sigma of the sample mean)
    var = a.w.reshape(-1, 3).var(axis=0)
    assert np.all(np.abs(var - d ** 2 / 3) < 4 * d ** 2 * 0.3 / np.sqrt(20000))
