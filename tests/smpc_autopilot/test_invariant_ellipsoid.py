"""The robustly invariant ellipsoid by LMI: exact where the answer is known in closed form,
invariant where it is not, and no certificate where none can exist."""

import math

import numpy as np
import pytest

from smpc_autopilot.invariant_ellipsoid import invariance_violation, invariant_ellipsoid


def _scalar(a_values, b=0.0):
    A = np.array([[[a]] for a in a_values])
    B = np.full((len(a_values), 1, 1), b)
    return A, B


def test_a_scalar_loop_gets_its_minimal_invariant_interval():
    """x+ = a x + w, |w| <= d: the smallest invariant interval is d / (1 - |a|), for every a
    of the grid at once (0.1 / 0.4 for a in {0.5, -0.6}); the S-procedure is lossless for one
    state, so the sweep finds it to the refinement's resolution."""
    A, B = _scalar([0.5, -0.6])
    cert = invariant_ellipsoid(A, B, [0.1], [1.0], [1.0], K=np.zeros((1, 1)))
    assert cert.found and cert.scale == pytest.approx(0.25, rel=0.02)
    assert cert.scale >= 0.25 * (1 - 1e-6)            # never below the true one
    assert cert.contraction == pytest.approx(0.6, abs=0.05)   # lambda = |a| r / (|a| r + d)
    assert invariance_violation(cert, A, B, [0.1]) <= 1e-6
    assert cert.lmi_min_eigenvalue >= 0.0


def test_the_lmi_gain_makes_an_unstable_loop_hold_the_noise_alone():
    """x+ = x + u + w: u = -x leaves x+ = w, the interval |x| <= d; the LMI's gain gets it."""
    A, B = _scalar([1.0], b=1.0)
    cert = invariant_ellipsoid(A, B, [0.1], [1.0], [1.0])
    assert cert.found and cert.scale == pytest.approx(0.1, rel=0.05)
    assert cert.K[0, 0] == pytest.approx(-1.0, abs=0.1)


def test_a_lightly_damped_pair_under_switching_models_is_certified_soundly():
    """A 0.5 Hz mode at damping 0.2 and 0.3 (dt 0.1 s), input on the second state: the
    ellipsoid found holds every grid model and noise vertex on its surface, inside the
    widened box, the LMI's gain inside the input margin."""
    models = []
    for zeta in (0.2, 0.3):
        wn = 2 * math.pi * 0.5
        Ac = np.array([[0.0, 1.0], [-wn ** 2, -2 * zeta * wn]])
        models.append(np.eye(2) + 0.1 * Ac)
    A = np.array(models)
    B = np.array([[[0.0], [0.1]]] * 2)
    noise, box = np.array([0.01, 0.02]), np.array([0.1, 0.3])
    cert = invariant_ellipsoid(A, B, noise, box, [2.0])
    assert cert.found and cert.lmi_min_eigenvalue >= 0.0
    assert invariance_violation(cert, A, B, noise) <= 1e-6
    assert np.all(cert.half_width_over_box <= cert.scale * (1 + 1e-6))
    assert np.all(np.sqrt(np.diag(cert.Q)) <= cert.scale * box * (1 + 1e-6))
    # |K x| <= margin on the ellipsoid: the support of K over it
    assert math.sqrt((cert.K @ cert.Q @ cert.K.T).item()) <= 2.0 * (1 + 1e-6)


def test_no_certificate_where_no_invariant_set_exists():
    """A marginally stable loop with no feedback drifts with the noise: no ellipsoid."""
    A, B = _scalar([1.0])
    cert = invariant_ellipsoid(A, B, [0.1], [1.0], [1.0], K=np.zeros((1, 1)))
    assert not cert.found and cert.scale == math.inf and np.all(np.isnan(cert.Q))
    with pytest.raises(ValueError, match="nothing to check"):
        invariance_violation(cert, A, B, [0.1])


def test_a_slow_loop_is_certified_close_to_its_spectral_radius():
    """x+ = 0.998 x + w: the contraction must sit in (0.998^2, 1), where a fixed grid ending
    at 1 - lambda = 0.004 found nothing; the exact interval is 0.1 / 0.002 = 50."""
    A, B = _scalar([0.998])
    cert = invariant_ellipsoid(A, B, [0.1], [100.0], [1.0], K=np.zeros((1, 1)))
    assert cert.found and cert.scale * 100.0 == pytest.approx(50.0, rel=0.03)


def test_a_state_kept_at_its_box_limits_the_widening():
    """Widening only the second state: the first must fit its own box, or nothing is found."""
    A, B = _scalar([0.5])
    A2 = np.array([np.diag([0.5, 0.5])])
    B2 = np.zeros((1, 2, 1))
    K = np.zeros((1, 2))
    kept = invariant_ellipsoid(A2, B2, [0.1, 0.1], [1.0, 1.0], [1.0], K=K, scaled_states=[1])
    assert kept.found and kept.half_width_over_box[0] <= 1.0 + 1e-6
    tight = invariant_ellipsoid(A2, B2, [0.1, 0.1], [0.1, 1.0], [1.0], K=K, scaled_states=[1])
    assert not tight.found                      # the first state's 0.2 reach exceeds 0.1


@pytest.mark.parametrize("noise, box, scaled, words", [
    ([0.1], [0.0], None, "positive"),
    ([0.0], [1.0], None, "positive"),
    ([0.1], [1.0], [], "scaled_states"),
    ([0.1], [1.0], [1], "scaled_states"),
    ([0.1], [1.0], [-1], "scaled_states"),
])
def test_bad_input_is_refused(noise, box, scaled, words):
    A, B = _scalar([0.5])
    with pytest.raises(ValueError, match=words):
        invariant_ellipsoid(A, B, noise, box, [1.0], K=np.zeros((1, 1)), scaled_states=scaled)
