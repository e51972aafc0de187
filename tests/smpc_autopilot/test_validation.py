"""Closed loop on the linear models with sampled q and w (no JSBSim in the loop)."""

import numpy as np
import pytest

from smpc_autopilot.design import design_smpc
from smpc_autopilot.validation import ClosedLoopSettings, clopper_pearson, simulate_loop

pytestmark = pytest.mark.slow


def test_clopper_pearson_known_values():
    lo, hi = clopper_pearson(0, 100, 0.95)
    assert lo == 0.0 and np.isclose(hi, 1 - 0.025 ** (1 / 100), rtol=1e-9)
    lo, hi = clopper_pearson(50, 100, 0.95)
    assert lo < 0.5 < hi and np.isclose(lo, 1 - hi, rtol=1e-9)


@pytest.mark.parametrize("q_per_step", [True, False], ids=["q_iid", "q_constant"])
def test_recursive_feasibility_and_violation_synthetic(small_design, small_settings, q_per_step):
    eps = small_settings.epsilon
    for loop in (small_design.longitudinal, small_design.lateral):
        noise = np.array(loop.info["noise_halfwidth_used"])
        res = simulate_loop(loop, ClosedLoopSettings(2000, noise, q_per_step=q_per_step),
                            np.random.default_rng(3))
        print(f"\n{loop.name} ({'q i.i.d.' if q_per_step else 'q constant'})\n"
              + res.report(loop.states, eps))
        assert np.all(res.violation_rate <= eps)
        if loop.name == "longitudinal":      # lateral: see the xfail test below
            assert res.infeasible_steps == 0
        else:
            assert res.infeasible_steps < 0.05 * res.steps


@pytest.fixture(scope="module")
def jsbsim_design(tmp_path_factory, small_settings):
    s = small_settings.replace(horizon_steps=5, sample_count_override=2000,
                               interpolation_check_points=1)
    return design_smpc(s, cache_dir=tmp_path_factory.mktemp("smpc_jsbsim"))


def test_on_the_jsbsim_linear_models(jsbsim_design, small_settings):
    eps = small_settings.epsilon
    long, lat = jsbsim_design.longitudinal, jsbsim_design.lateral
    assert long.spectral_radius_max < 1 and lat.spectral_radius_max < 1
    assert long.info["feasible_at_trim"] and lat.info["feasible_at_trim"]
    err = jsbsim_design.info["interpolation_error"]
    assert err["longitudinal"]["A"] < 0.1 and err["lateral"]["A"] < 0.1
    for loop in (long, lat):
        res = simulate_loop(loop, ClosedLoopSettings(3000, np.array(
            loop.info["noise_halfwidth_used"])), np.random.default_rng(11))
        print(f"\n{loop.name} (JSBSim linear models)\n" + res.report(loop.states, eps))
        assert np.all(res.violation_rate <= eps)
    res = simulate_loop(long, ClosedLoopSettings(3000, np.array(
        long.info["noise_halfwidth_used"])), np.random.default_rng(12))
    assert res.infeasible_steps == 0


def test_lateral_recursive_feasibility_on_the_jsbsim_linear_models(jsbsim_design):
    """Seen, not certified: with the partitioned compression (4 cells) no step of 3000 on
    the lateral JSBSim models falls back (with one cell, 1-3 % did)."""
    lat = jsbsim_design.lateral
    res = simulate_loop(lat, ClosedLoopSettings(3000, np.array(
        lat.info["noise_halfwidth_used"])), np.random.default_rng(11))
    assert res.infeasible_steps == 0
