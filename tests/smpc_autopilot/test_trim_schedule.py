"""The trim schedule over airspeed and the QP's input rows shifted with it."""

import numpy as np
import pytest

from smpc_autopilot.autopilot import AttitudeReference, SMPCAutopilot
from smpc_autopilot.trim_schedule import TrimSchedule, trim_schedule_from_provider

from .synthetic_models import synthetic_linearize


def test_schedule_interpolates_between_and_holds_beyond():
    schedule = TrimSchedule(np.array([10.0, 12.0, 14.0]),
                            np.array([[10, 0.2, 0.2, 0, 100], [12, 0.1, 0.1, 0, 100],
                                      [14, 0.05, 0.05, 0, 100]], float),
                            np.array([[0.3, -0.05], [0.4, 0.0], [0.6, 0.05]]))
    x, u = schedule.at(12.0)
    assert x[1] == 0.1 and list(u) == [0.4, 0.0]
    x, u = schedule.at(13.0)
    assert x[1] == pytest.approx(0.075) and u == pytest.approx([0.5, 0.025])
    assert schedule.at(5.0)[1] == pytest.approx([0.3, -0.05])   # held at the ends
    assert schedule.at(30.0)[1] == pytest.approx([0.6, 0.05])
    with pytest.raises(ValueError, match="increasing"):
        TrimSchedule(np.array([12.0, 10.0]), np.zeros((2, 5)), np.zeros((2, 2)))


def test_schedule_from_a_provider_returns_its_trims():
    schedule = trim_schedule_from_provider(synthetic_linearize, 0.1, speed_scales=(0.8, 1.0, 1.2))
    for s in (0.8, 1.0, 1.2):
        lon = synthetic_linearize(speed_scale=s).longitudinal
        x, u = schedule.at(lon.x_trim[0])
        np.testing.assert_allclose(x, lon.x_trim, atol=1e-12)
        np.testing.assert_allclose(u, lon.u_trim, atol=1e-12)


def test_input_rows_move_with_the_trim(small_design):
    for loop in (small_design.longitudinal, small_design.lateral):
        kinds = np.array(loop.info["row_kinds"])
        assert loop.G_u.shape == (len(loop.h), loop.m)
        nonzero = np.any(loop.G_u != 0, axis=1)
        assert set(kinds[nonzero]) <= {"input", "terminal_input", "first_step_input"}
        assert np.all(np.isin(loop.G_u, (-1.0, 0.0, 1.0)))
        first = kinds == "first_step_input"
        assert np.all(np.abs(loop.G_u[first]).sum(axis=1) == 1)  # u_0 = K dx + v_0 rows
        dx = np.zeros(loop.n)
        du = np.full(loop.m, 0.05)
        np.testing.assert_allclose(loop.rhs(dx, du), loop.rhs(dx) - loop.G_u @ du)


def test_autopilot_regulates_about_the_scheduled_trim(small_design):
    """At the scheduled equilibrium of another airspeed, dx = 0 and the command is its trim."""
    ap = SMPCAutopilot(small_design)
    schedule = small_design.trim_schedule
    assert schedule is not None
    speed = 0.5 * (schedule.airspeed_mps[2] + schedule.airspeed_mps[3])
    x_trim, u_trim = schedule.at(speed)
    out = ap.step(x_trim, np.zeros(4), AttitudeReference(speed, x_trim[4], 0.0))
    np.testing.assert_allclose(out.longitudinal.dx, 0.0, atol=1e-12)
    assert not out.longitudinal.fallback
    assert out.command.throttle == pytest.approx(u_trim[0], abs=1e-6)
    assert out.command.elevator == pytest.approx(u_trim[1], abs=1e-6)
