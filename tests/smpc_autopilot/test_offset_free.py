import math

import numpy as np
import pytest

from aircraft.earth import GRAVITY_MPS2
from smpc_autopilot.offset_free import (DisturbanceObserver, SteadyTarget,
                                        coordinated_turn_disturbance)


def _model(rng, n=4, m=1):
    A = 0.9 * np.eye(n) + 0.05 * rng.standard_normal((n, n))
    B = rng.standard_normal((n, m))
    return A, B


def test_target_is_an_equilibrium_with_the_tracked_values(rng):
    A, B = _model(rng, 5, 2)
    tgt = SteadyTarget(A, B, ("a", "b", "c", "d", "e"), ("a", "e"))
    d = rng.standard_normal(5) * 0.01
    xs, us = tgt.solve(d, np.array([0.3, -1.0]))
    np.testing.assert_allclose(A @ xs + B @ us + d, xs, atol=1e-12)
    assert xs[0] == pytest.approx(0.3) and xs[4] == pytest.approx(-1.0)


def test_target_rejects_a_wrong_number_of_tracked_states(rng):
    A, B = _model(rng)
    with pytest.raises(ValueError, match="tracked states"):
        SteadyTarget(A, B, ("v", "p", "r", "phi"), ("phi", "p"))


def test_observer_converges_to_a_constant_disturbance(rng):
    A, B = _model(rng)
    d = np.array([0.01, -0.02, 0.005, 0.0])
    obs = DisturbanceObserver(A, B, gain=0.1)
    x, op, uop = np.zeros(4), np.zeros(4), np.zeros(1)
    for _ in range(300):
        obs.update(x, op, uop)
        u = np.array([0.01 * math.sin(len(x))])
        obs.applied(u, np.zeros(4))
        x = A @ x + B @ u + d
    obs.update(x, op, uop)
    np.testing.assert_allclose(obs.d_hat, d, atol=1e-10)
    with pytest.raises(ValueError, match="gain"):
        DisturbanceObserver(A, B, gain=0.0)


def test_coordinated_turn_disturbance_closed_form():
    states = ("u", "alpha", "theta", "q", "h")
    assert np.array_equal(coordinated_turn_disturbance(states, 0.0, 13.5, 0.1), np.zeros(5))
    phi, u, dt = 0.4, 13.5, 0.1
    d = coordinated_turn_disturbance(states, phi, u, dt)
    omega = GRAVITY_MPS2 * math.tan(phi) / u
    assert d[2] == pytest.approx(-omega * math.sin(phi) * dt)
    assert d[1] == pytest.approx(-GRAVITY_MPS2 * (1 - math.cos(phi)) / u * dt)
    assert d[0] == d[3] == d[4] == 0.0
    # symmetric in the bank's sign
    np.testing.assert_allclose(coordinated_turn_disturbance(states, -phi, u, dt), d)
