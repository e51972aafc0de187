import numpy as np
import pytest

from smpc_autopilot.autopilot import (AttitudeReference, LoopController, SMPCAutopilot,
                                      nominal_model)
from smpc_autopilot.qp import UNCONSTRAINED_OPTIMAL, LoopQP


def test_step_at_trim_returns_trim_and_records(small_design):
    ap = SMPCAutopilot(small_design)
    L, T = small_design.longitudinal, small_design.lateral
    out = ap.step(L.x_trim, T.x_trim, AttitudeReference(L.x_trim[0], L.x_trim[4], 0.0))
    assert np.isclose(out.command.throttle, L.u_trim[0], atol=1e-6)
    assert np.isclose(out.command.elevator, L.u_trim[1], atol=1e-6)
    assert np.isclose(out.command.aileron, T.u_trim[0], atol=1e-6)
    # at trim no constraint is active: the unconstrained optimum (v = 0) serves, no solver runs
    assert not out.longitudinal.fallback and out.longitudinal.iterations == 0
    assert out.longitudinal.status == UNCONSTRAINED_OPTIMAL
    assert out.longitudinal.solve_time_s > 0 and ap.period_s == 0.1
    assert out.longitudinal.kappa == 1.0
    assert ap.loop_steps == {"longitudinal": {"hard": 1, "soft": 0, "feedback": 0},
                             "lateral": {"hard": 1, "soft": 0, "feedback": 0}}


def test_regulate_policy_is_K_dx_plus_v0(small_design):
    L = small_design.longitudinal
    ctl = LoopController(L, "daqp")
    x = L.x_trim.copy()
    x[4] += 0.1
    u, rec = ctl.regulate(x, L.x_trim)
    v = LoopQP(L, "daqp").solve(x - L.x_trim).v
    assert np.allclose(u, L.u_trim + L.K @ (x - L.x_trim) + v[:2], atol=1e-9)
    assert rec.fallback_kind == "" and rec.dx == pytest.approx(tuple(x - L.x_trim))


def test_far_state_falls_back_to_the_soft_qp_saturated_and_counts(small_design):
    L, T = small_design.longitudinal, small_design.lateral
    long, lat = LoopController(L), LoopController(T)
    x = L.x_trim.copy()
    x[0] -= 8.0            # far outside the box: the hard QP is infeasible
    xl = T.x_trim.copy()
    xl[3] = 1.0
    for _ in range(3):
        ul, rl = long.regulate(x, L.x_trim)
        ua, ra = lat.regulate(xl, T.x_trim)
    assert rl.fallback and ra.fallback
    assert rl.fallback_kind in ("soft_qp", "linear_feedback")
    assert long.counts["hard"] == 0 and sum(long.counts.values()) == 3
    assert 0.0 <= ul[0] <= 1.0 and abs(ul[1]) <= 0.2 and abs(ua[0]) <= 0.2
    assert ua[0] == -0.2     # phi 1 rad too high: full opposite aileron


def test_without_soft_fallback_far_state_is_linear_feedback(small_design):
    T = small_design.lateral
    ctl = LoopController(T, soft_fallback=False)
    xl = T.x_trim.copy()
    xl[3] = 1.0
    u, rec = ctl.regulate(xl, T.x_trim)
    assert rec.fallback_kind == "linear_feedback" and ctl.counts["feedback"] == 1
    assert u[0] == pytest.approx(np.clip(T.u_trim + T.K @ (xl - T.x_trim), -0.2, 0.2)[0])


def _simulate_track(loop, steps, d_true, y_ref, use_observer=True):
    """The loop's nominal model plus an unknown constant disturbance, flown by track()."""
    A0, B0 = nominal_model(loop)
    ctl = LoopController(loop, "daqp")
    if not use_observer:
        ctl.observer.gain = 0.0
    x = loop.x_trim.copy()
    for _ in range(steps):
        u, rec = ctl.track(x, loop.x_trim, loop.u_trim, y_ref)
        x = loop.x_trim + A0 @ (x - loop.x_trim) + B0 @ (u - loop.u_trim) + d_true
    return x, ctl


def test_offset_free_tracking_removes_the_offset_of_an_unknown_disturbance(small_design):
    L = small_design.longitudinal
    # a heavy aircraft's offset, seen by the nominal model as a constant disturbance
    d_true = np.array([-0.004, 0.002, 0.0, -0.004, 0.0])
    y_ref = np.array([L.x_trim[0], L.x_trim[4] + 1.0])     # climb 1 m
    x, ctl = _simulate_track(L, 600, d_true, y_ref)
    assert abs(x[4] - y_ref[1]) < 1e-3 and abs(x[0] - y_ref[0]) < 1e-3
    np.testing.assert_allclose(ctl.observer.d_hat, d_true, atol=1e-6)
    assert ctl.counts["hard"] == 600
    # without the estimate the same loop keeps an offset
    x0, _ = _simulate_track(L, 600, d_true, y_ref, use_observer=False)
    assert abs(x0[4] - y_ref[1]) > 10 * abs(x[4] - y_ref[1]) and abs(x0[4] - y_ref[1]) > 0.01


def test_lateral_tracks_a_bank_reference_to_the_model_s_steady_turn(small_design):
    T = small_design.lateral
    A0, B0 = nominal_model(T)
    x, ctl = _simulate_track(T, 300, np.zeros(4), np.array([0.3]))
    assert x[3] == pytest.approx(0.3, abs=1e-4)
    # a steady turn of the model: x = A x + B u (u the last command)
    u, _ = ctl.track(x, T.x_trim, T.u_trim, np.array([0.3]))
    np.testing.assert_allclose(A0 @ x + B0 @ (u - T.u_trim), x, atol=1e-4)


def test_nominal_model_is_the_interpolant_at_the_centre(small_design):
    import dataclasses

    L = small_design.longitudinal
    A0, B0 = nominal_model(L)
    np.testing.assert_array_equal(A0, L.A_grid[len(L.A_grid) // 2])    # odd grid: centre
    corners = dataclasses.replace(L, A_grid=L.A_grid[[0, 2, 6, 8, 18, 20, 24, 26]],
                                  B_grid=L.B_grid[[0, 2, 6, 8, 18, 20, 24, 26]])
    A2, _ = nominal_model(corners)                                     # even grid: the mean
    np.testing.assert_allclose(A2, corners.A_grid.mean(axis=0), rtol=1e-12)


def test_both_autopilots_satisfy_the_autopilot_protocol(small_design):
    from smpc_autopilot.autopilot import Autopilot, SMPCAutopilot

    ap = SMPCAutopilot(small_design)
    assert isinstance(ap, Autopilot)
    assert set(ap.loop_steps) == {"longitudinal", "lateral"}
    assert not isinstance(object(), Autopilot)
