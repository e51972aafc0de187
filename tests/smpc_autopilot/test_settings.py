import pytest

from smpc_autopilot.settings import (MEASURED_NOISE_LAT, MEASURED_NOISE_LONG, TABLE_II_LAT,
                                     TABLE_II_LONG, SettingsError, SMPCSettings)


def test_defaults_are_the_papers_tables():
    s = SMPCSettings()
    assert s.horizon_steps == 15 and s.epsilon == 0.05 and s.delta == 1e-3 and s.dt_s == 0.1
    assert s.q_long_diag == (1e6, 40.0, 40.0, 1e5, 1e5)
    assert s.r_long_diag == (400.0, 3e-3)
    assert s.q_lat_diag == (10.0, 10.0, 10.0, 1e6)
    assert s.r_lat_diag == (1e6,)
    assert s.state_box_long_si == (2.0, 0.1, 0.1, 0.1, 2.0)
    assert s.state_box_lat_si == (2.0, 0.1, 0.1, 0.1)
    # Table II is kept by name; the design's W is the plant's measured one-step residual
    assert TABLE_II_LONG == (1.5, 1e-2, 1e-2, 1e-2, 0.1)
    assert TABLE_II_LAT == (1.5, 1e-2, 1e-2, 1e-2)
    assert s.noise_long_halfwidth_si == MEASURED_NOISE_LONG and s.noise_scale == 1.0
    assert s.noise_lat_halfwidth_si == MEASURED_NOISE_LAT
    assert s.elevator_limit == 0.2 and s.aileron_limit == 0.2
    assert (s.throttle_min, s.throttle_max) == (0.0, 1.0)
    assert s.uncertainty_fraction == 0.3


@pytest.mark.parametrize("field,value,word", [
    ("epsilon", 0.0, "epsilon"), ("epsilon", 1.0, "epsilon"), ("delta", 2.0, "delta"),
    ("horizon_steps", 0, "horizon_steps"), ("q_long_diag", (1, 0, 1, 1, 1), "positive definite"),
    ("r_lat_diag", (-1.0,), "positive definite"), ("q_lat_diag", (1, 1, 1), "4 values"),
    ("reduction_method", "magic", "reduction_method"), ("dt_s", -0.1, "dt_s"),
])
def test_bad_values_raise_one_line_naming_the_field(field, value, word):
    with pytest.raises(SettingsError) as exc:
        SMPCSettings(**{field: value})
    assert word in str(exc.value) and "\n" not in str(exc.value)


def test_frozen():
    s = SMPCSettings()
    with pytest.raises(Exception):
        s.epsilon = 0.1  # type: ignore[misc]


@pytest.mark.parametrize("heading_deg", [0.0, 90.0])
def test_default_noise_box_covers_the_plants_measured_residuals(heading_deg):
    """The design's W is the plant's 99th percentile of |x+ - A x - B u| (a fresh seed and a
    flight along and across the wind, not those it was measured on)."""
    from aircraft.residuals import ResidualFlightSettings, measure_residuals

    meas = measure_residuals(ResidualFlightSettings(duration_s=300.0, seed=11,
                                                    heading_deg=heading_deg))
    for loop, box in ((meas.longitudinal, MEASURED_NOISE_LONG), (meas.lateral, MEASURED_NOISE_LAT)):
        for name, w in zip(loop.states, box):
            p99 = loop.statistics[name].p99
            assert p99 <= 1.1 * w, f"{loop.loop} {name}: p99 {p99:.4g} above W {w:.4g}"
