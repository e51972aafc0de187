"""The guarantee check on the linear models (``python scripts/validate_smpc.py``): the
one-sided Clopper-Pearson bound against known values, the Monte Carlo's counts, premises and
seeding on the small synthetic design, its detection of violations, and the CLI."""

import dataclasses

import numpy as np
import pytest
from scipy.stats import binom

from campaigns.metrics import DEVIATION_BOUNDS
from smpc_autopilot.validation import (LinearCheckError, LinearCheckSettings, PREMISES,
                                       clopper_pearson, clopper_pearson_upper,
                                       deviation_names, linear_monte_carlo, model_at)


def test_clopper_pearson_upper_known_values():
    # k = 0: closed form 1 - (1 - c)^(1/n); 1000 runs at 0.99 give 0.46 %
    assert clopper_pearson_upper(0, 100, 0.95) == pytest.approx(1 - 0.05 ** (1 / 100),
                                                                rel=1e-12)
    assert clopper_pearson_upper(0, 1000, 0.99) == pytest.approx(1 - 0.01 ** (1 / 1000),
                                                                 rel=1e-12)
    # the tabulated 1 of 10 at 95 % one-sided (the upper end of the 90 % two-sided interval)
    assert clopper_pearson_upper(1, 10, 0.95) == pytest.approx(0.3942, abs=5e-5)
    assert clopper_pearson_upper(1, 10, 0.95) == pytest.approx(clopper_pearson(1, 10, 0.90)[1],
                                                               rel=1e-12)
    # the defining equation P{Bin(n, p_u) <= k} = 1 - c
    for k, n, c in ((3, 20, 0.99), (50, 59206, 0.99), (7, 1000, 0.9)):
        assert binom.cdf(k, n, clopper_pearson_upper(k, n, c)) == pytest.approx(1 - c,
                                                                                 rel=1e-8)
    assert clopper_pearson_upper(5, 5, 0.99) == 1.0
    for bad in ((-1, 10, 0.9), (11, 10, 0.9), (0, 0, 0.9), (1, 10, 1.0), (1, 10, 0.0)):
        with pytest.raises(ValueError):
            clopper_pearson_upper(*bad)


def test_model_at_a_grid_node_is_that_grid_model(small_design):
    loop = small_design.longitudinal
    A, B = model_at(loop, np.array([-1.0, -1.0, -1.0]))
    np.testing.assert_array_equal(A, loop.A_grid[0])
    np.testing.assert_array_equal(B, loop.B_grid[0])


def test_names_are_the_flight_log_deviation_columns(small_design):
    names = deviation_names(small_design.longitudinal) + deviation_names(small_design.lateral)
    assert names == tuple(DEVIATION_BOUNDS)


@pytest.fixture(scope="module")
def small_check(small_design):
    cfg = LinearCheckSettings(runs=24, steps=6, seed=4)
    return cfg, linear_monte_carlo(small_design.longitudinal, small_design.lateral, cfg)


def test_layout_and_counts_are_consistent(small_check):
    cfg, result = small_check
    assert result["settings"]["steps"] == 6 and result["epsilon"] == 0.05
    for premise in PREMISES:
        res = result[premise]
        assert set(res["states"]) == set(DEVIATION_BOUNDS)
        for table, steps in ((res["states"], 6), (res["prediction"]["states"], 4),
                             (res["prediction"]["inputs"], 4)):
            for e in table.values():
                k = e["by_step"]["violations"]
                assert len(k) == steps and all(0 <= x <= cfg.runs for x in k)
                assert e["violation_share"] == max(k) / cfg.runs
                assert e["upper_bound"] == pytest.approx(max(
                    clopper_pearson_upper(x, cfg.runs, cfg.confidence) for x in k))
                assert e["verdict"] in ("met", "not_shown", "exceeded")
        assert set(res["prediction"]["inputs"]) == {"throttle", "elevator", "aileron"}
        inf = res["infeasible"]
        total = sum(v["infeasible"] for v in inf.values())
        assert res["infeasible_share"] == pytest.approx(total / (2 * cfg.runs * 6))
        for v in inf.values():
            assert sum(v["by_step"]) == v["infeasible"] and sum(v["status"].values()) == 6 * 24
            assert v["runs_with_infeasible"] <= min(v["infeasible"], cfg.runs)
    # 24 runs cannot show epsilon = 0.05 at 0.99 even without violations: said plainly
    assert any("90 runs are needed" in note for note in result["notes"])


def test_premises_agree_exactly_when_q_does_not_matter(small_design):
    """Every grid model the nominal one: q has no effect, and the two premises, flown on the
    same start states and noise, give the same counts."""
    def certain(loop):
        G = loop.A_grid.shape[0]
        return dataclasses.replace(loop, A_grid=np.repeat(loop.A_grid[G // 2][None], G, 0),
                                   B_grid=np.repeat(loop.B_grid[G // 2][None], G, 0))

    cfg = LinearCheckSettings(runs=8, steps=5, seed=9)
    result = linear_monte_carlo(certain(small_design.longitudinal),
                                certain(small_design.lateral), cfg)
    iid, fixed = result["iid"], result["fixed"]

    def same(a, b):  # counts exactly; the largest |dx| / box up to the interpolant's rounding
        for name in a:
            assert a[name]["by_step"]["violations"] == b[name]["by_step"]["violations"]
            if "max_abs_over_bound" in a[name]:
                assert a[name]["max_abs_over_bound"] == pytest.approx(
                    b[name]["max_abs_over_bound"], rel=1e-9)

    same(iid["states"], fixed["states"])
    same(iid["prediction"]["states"], fixed["prediction"]["states"])
    same(iid["prediction"]["inputs"], fixed["prediction"]["inputs"])
    assert iid["infeasible"] == fixed["infeasible"]
    # with the uncertain grid the premises differ (q drawn per step or once)
    real = linear_monte_carlo(small_design.longitudinal, small_design.lateral, cfg)
    ratios = {p: [e["max_abs_over_bound"] for e in real[p]["states"].values()]
              for p in PREMISES}
    assert not np.allclose(ratios["iid"], ratios["fixed"], rtol=1e-6)


def test_violations_are_seen_when_the_box_is_small(small_design):
    """The counted box shrunk to 2 % (the QP's constraints unchanged): the check must see
    the states outside and say so."""
    def shrunk(loop):
        return dataclasses.replace(loop, state_box=0.02 * loop.state_box)

    cfg = LinearCheckSettings(runs=30, steps=4, seed=2)
    result = linear_monte_carlo(shrunk(small_design.longitudinal),
                                shrunk(small_design.lateral), cfg)
    exceeded = [n for n, e in result["iid"]["states"].items() if e["verdict"] == "exceeded"]
    assert exceeded
    for name in exceeded:
        e = result["iid"]["states"][name]
        assert e["violation_share"] > 0.05 and e["max_abs_over_bound"] > 1.0
        assert any(note.startswith(f"iid, closed loop: {name} upper bound") for note in
                   result["notes"])


def test_same_seed_same_result_whatever_the_workers(small_design):
    cfg = LinearCheckSettings(runs=6, steps=3, seed=1)
    one = linear_monte_carlo(small_design.longitudinal, small_design.lateral, cfg, workers=1)
    two = linear_monte_carlo(small_design.longitudinal, small_design.lateral, cfg, workers=2)
    assert two["workers"] == 2
    for premise in PREMISES:
        assert one[premise] == two[premise]


def test_settings_errors_name_the_field():
    with pytest.raises(LinearCheckError, match="start-fraction"):
        LinearCheckSettings(start_fraction=0.0)
