"""One-step residuals of the linear models in the plant: closed-form truths, contracts, the CLI."""

import json
import math
from pathlib import Path

import numpy as np
import pytest

from aircraft.linear_models import LATERAL_STATES, LONGITUDINAL_STATES, DiscreteLinearModel
from aircraft.residuals import (
    TABLE_II_LAT,
    TABLE_II_LONG,
    ResidualFlightSettings,
    OBSERVER_TIME_CONSTANT_S,
    holding_gain,
    less_observed_offset,
    measure_residuals,
)

REPO = Path(__file__).resolve().parents[2]
CALM = dict(turbulence="none", turbulence_wind_20ft_mps=0.0, wind_mps=0.0)
NO_EXCITATION = dict(excitation_throttle=0.0, excitation_elevator=0.0, excitation_aileron=0.0)
STATISTICS = {"state", "unit", "p50", "p90", "p99", "max", "mean_abs", "mean", "std",
              "max_abs_deviation", "lag1_autocorrelation", "p99_less_offset", "table_ii",
              "p99_over_table_ii"}


@pytest.fixture(scope="module")
def turbulent():
    return measure_residuals(ResidualFlightSettings(duration_s=60.0, seed=3))


@pytest.fixture(scope="module")
def calm():
    return measure_residuals(ResidualFlightSettings(duration_s=60.0, seed=3, **CALM))


def _scalar_model(a: float, b: float) -> DiscreteLinearModel:
    one = np.array([[1.0]])
    return DiscreteLinearModel(
        A=a * one, B=b * one, dt_s=0.1, states=("x",), state_units=("-",), inputs=("u",),
        input_units=("-",), x_trim=np.zeros(1), u_trim=np.zeros(1), A_continuous=one,
        B_continuous=one)


def test_holding_gain_scalar_riccati():
    # a = b = q = r = 1: P = P - P^2 / (1 + P) + 1, so P = (1 + sqrt 5) / 2, K = -P / (1 + P)
    p = (1.0 + math.sqrt(5.0)) / 2.0
    k = holding_gain(_scalar_model(1.0, 1.0), (1.0,), (1.0,))
    assert k.shape == (1, 1)
    assert k[0, 0] == pytest.approx(-p / (1.0 + p), abs=1e-12)


@pytest.mark.slow
def test_calm_air_at_trim_without_excitation_has_no_residual():
    # trimmed, nothing moves: w is the trim's and the linearization's precision only
    result = measure_residuals(ResidualFlightSettings(duration_s=20.0, **CALM, **NO_EXCITATION))
    for loop in (result.longitudinal, result.lateral):
        assert np.max(np.abs(loop.residuals)) < 1e-5, loop.loop


def test_turbulence_dominates_the_calm_air_residual(turbulent, calm):
    # calm air with the same excitation leaves the model's own error: propeller lag, the
    # plant's one-frame input delay; the gust-driven states are several times larger
    for name in ("longitudinal", "lateral"):
        t, c = getattr(turbulent, name), getattr(calm, name)
        ratio = c.p99() / t.p99()
        shown = dict(zip(t.states, np.round(ratio, 3), strict=True))
        assert np.all(ratio < 0.75), f"{name}: calm/turbulent p99 {shown}"
    for name, states in (("longitudinal", ("u", "alpha", "h")), ("lateral", ("v", "p"))):
        t, c = getattr(turbulent, name), getattr(calm, name)
        for s in states:
            assert c.statistics[s].p99 < 0.25 * t.statistics[s].p99, f"{name} {s}"


def test_residual_is_the_one_step_model_miss(turbulent):
    for loop in (turbulent.longitudinal, turbulent.lateral):
        dx, du = loop.state_deviation, loop.input_deviation
        expected = dx[1:] - dx[:-1] @ loop.model.A.T - du @ loop.model.B.T
        np.testing.assert_array_equal(loop.residuals, expected)
        st = loop.statistics[loop.states[0]]
        magnitude = np.abs(loop.residuals[:, 0])
        assert st.p50 <= st.p90 <= st.p99 <= st.max == magnitude.max()
        assert st.mean == pytest.approx(loop.residuals[:, 0].mean(), abs=1e-15)


@pytest.mark.slow
def test_same_seed_same_numbers_other_seed_other_numbers():
    settings = ResidualFlightSettings(duration_s=15.0, seed=5)
    a, b = measure_residuals(settings), measure_residuals(settings)
    other = measure_residuals(ResidualFlightSettings(duration_s=15.0, seed=6))
    for name in ("longitudinal", "lateral"):
        np.testing.assert_array_equal(getattr(a, name).residuals, getattr(b, name).residuals)
        assert not np.array_equal(getattr(a, name).residuals, getattr(other, name).residuals)
    assert a.as_dict() == b.as_dict()
    assert a.turbulence_seed == b.turbulence_seed != other.turbulence_seed


def test_record_names_shapes_and_units(turbulent):
    record = json.loads(json.dumps(turbulent.as_dict(), allow_nan=False))
    assert record["samples"] == turbulent.samples == 600
    assert record["settings"]["seed"] == 3 and record["settings"]["duration_s"] == 60.0
    assert tuple(record["longitudinal"]) == LONGITUDINAL_STATES
    assert tuple(record["lateral"]) == LATERAL_STATES
    assert record["longitudinal"]["q"]["unit"] == "rad/s"
    assert record["lateral"]["v"]["unit"] == "m/s"
    for name, states, table in (("longitudinal", LONGITUDINAL_STATES, TABLE_II_LONG),
                                ("lateral", LATERAL_STATES, TABLE_II_LAT)):
        loop = getattr(turbulent, name)
        assert loop.residuals.shape == (600, len(states))
        assert loop.state_deviation.shape == (601, len(states))
        assert loop.input_deviation.shape == (600, len(loop.model.inputs))
        for i, s in enumerate(states):
            entry = record[name][s]
            assert set(entry) == STATISTICS
            assert entry["table_ii"] == table[i]
            assert entry["p99_over_table_ii"] == pytest.approx(entry["p99"] / table[i])
    assert record["saturated_samples"] == 0
    # near trim: the holding feedback keeps the excursion small
    assert record["longitudinal"]["u"]["max_abs_deviation"] < 1.0
    assert record["lateral"]["phi"]["max_abs_deviation"] < 0.05


@pytest.mark.parametrize("field, value", [
    ("duration_s", 0.0), ("warmup_s", -1.0), ("turbulence", "karman"),
    ("turbulence_wind_20ft_mps", -1.0), ("wind_mps", -0.5), ("mass_scale", 0.0),
    ("speed_scale", 4.0), ("excitation_elevator", 0.5), ("seed", -1),
])
def test_bad_settings_raise(field, value):
    with pytest.raises(ValueError, match=field.split("_")[0]):
        ResidualFlightSettings(**{field: value})


def test_the_observer_takes_a_constant_offset_out_of_the_residual():
    """A constant 1 plus white noise: what is left after the observer (2 s at 0.1 s) decays
    as (1 - lambda)^k to the noise; the observer is the autopilot's."""
    from smpc_autopilot.autopilot import OBSERVER_TIME_CONSTANT_S as AUTOPILOT_TAU

    assert OBSERVER_TIME_CONSTANT_S == AUTOPILOT_TAU
    noise = np.random.default_rng(0).uniform(-0.1, 0.1, (400, 1))
    left = less_observed_offset(1.0 + noise, 0.1)
    lam = 1.0 - math.exp(-0.1 / 2.0)
    np.testing.assert_allclose(left[0], 1.0 + noise[0])
    assert abs(left[200:].mean()) < 0.02 and np.abs(left[200:]).max() < 0.25
    np.testing.assert_allclose(less_observed_offset(np.ones((3, 1)), 0.1)[:, 0],
                               [1.0, 1.0 - lam, (1.0 - lam) ** 2])


@pytest.mark.slow
def test_the_estimates_residuals_are_larger_than_the_truths():
    """With the EKF on the sensor models in the loop the residuals are the estimate's:
    alpha's 99th percentile is several times the true state's (its slow offset), and the
    observer takes most of that offset away."""
    from campaigns.sil.sensing import EstimatedSensing

    settings = ResidualFlightSettings(duration_s=60.0, seed=3)
    est = measure_residuals(settings, lambda plant: EstimatedSensing(plant, 3, 0.1))
    ideal = measure_residuals(settings)
    assert est.sensing == "estimated" and ideal.sensing == "ideal"
    a_est, a_ideal = (r.longitudinal.statistics["alpha"] for r in (est, ideal))
    assert a_est.p99 > 2.0 * a_ideal.p99
    assert a_est.p99_less_offset < a_est.p99
