"""Linear models: contract (shapes, names, units), discretization, modes, doublets."""

import numpy as np
import pytest
from scipy.integrate import quad_vec
from scipy.linalg import expm

from aircraft.linear_models import linearize
from aircraft.validation import compare_doublet

DOUBLET_TOLERANCE = 0.10  # relative error, see aircraft.validation


@pytest.fixture(scope="module")
def models():
    return linearize()


def test_contract(models):
    lon, lat = models.longitudinal, models.lateral
    assert lon.states == ("u", "alpha", "theta", "q", "h")
    assert lon.inputs == ("throttle", "elevator")
    assert lon.state_units == ("m/s", "rad", "rad", "rad/s", "m")
    assert lat.states == ("v", "p", "r", "phi") and lat.inputs == ("aileron",)
    assert lon.A.shape == (5, 5) and lon.B.shape == (5, 2)
    assert lat.A.shape == (4, 4) and lat.B.shape == (4, 1)
    assert lon.dt_s == lat.dt_s == 0.1
    assert lon.x_trim[0] == pytest.approx(13.5 * np.cos(models.trim.alpha_rad))
    assert lon.u_trim == pytest.approx([models.trim.throttle, models.trim.elevator])
    assert not lon.A.flags.writeable


@pytest.mark.slow
def test_zero_order_hold(models):
    for loop in (models.longitudinal, models.lateral):
        n, m = loop.B.shape
        block = np.zeros((n + m, n + m))
        block[:n, :n], block[:n, n:] = loop.A_continuous, loop.B_continuous
        phi = expm(block * 0.1)
        np.testing.assert_allclose(loop.A, phi[:n, :n], atol=1e-12)
        # B against the quadrature of its definition, int_0^dt expm(A s) ds B
        integral, _ = quad_vec(lambda s: expm(loop.A_continuous * s), 0.0, 0.1, epsabs=1e-13)
        np.testing.assert_allclose(loop.B, integral @ loop.B_continuous, rtol=1e-9, atol=1e-12)


def test_longitudinal_modes(models):
    modes = models.longitudinal.modes()
    oscillatory = [m for m in modes if m.eigenvalue.imag > 0]
    assert len(oscillatory) == 2
    phugoid, short_period = sorted(oscillatory, key=lambda m: m.natural_frequency_radps)
    assert 0.3 < phugoid.natural_frequency_radps < 1.5 and phugoid.damping_ratio < 0.3
    assert 3.0 < short_period.natural_frequency_radps < 15.0
    assert 0.3 < short_period.damping_ratio < 1.0
    assert all(m.eigenvalue.real < 1e-3 for m in modes)


def test_lateral_modes(models):
    modes = models.lateral.modes()
    roll = max(modes, key=lambda m: m.natural_frequency_radps)
    assert roll.eigenvalue.imag == 0 and roll.time_constant_s < 0.5  # roll subsidence
    assert any(m.eigenvalue.imag > 0 for m in modes)  # dutch roll
    assert all(m.eigenvalue.real < 0 for m in modes)


@pytest.mark.slow
def test_a_function_of_the_uncertain_parameters(models):
    heavy = linearize(mass_scale=1.3)
    fast = linearize(speed_scale=1.3)
    assert heavy.trim.alpha_rad > models.trim.alpha_rad > fast.trim.alpha_rad
    assert fast.longitudinal.x_trim[0] > models.longitudinal.x_trim[0]
    light_inertia = linearize(inertia_scale=0.7)
    # roll control power goes with 1 / Jx
    assert light_inertia.lateral.B_continuous[1, 0] == pytest.approx(
        models.lateral.B_continuous[1, 0] / 0.7, rel=0.02)


@pytest.mark.parametrize("loop", ["longitudinal", "lateral"])
def test_doublet_matches_nonlinear_response(models, loop):
    comparison = compare_doublet(loop, amplitude=0.02, half_period_s=0.5, duration_s=3.0,
                                 models=models)
    print(loop, {k: round(v, 4) for k, v in comparison.relative_error.items()})
    worst = max(comparison.relative_error, key=comparison.relative_error.get)
    assert comparison.relative_error[worst] < DOUBLET_TOLERANCE, (
        f"{loop} doublet: {worst} misses by {comparison.relative_error[worst]:.1%}")
    excursion = np.max(np.abs(comparison.nonlinear - comparison.nonlinear[0]), axis=0)
    assert excursion.max() > 0.01  # the doublet did move the aircraft
