import numpy as np

from smpc_autopilot.autopilot import AttitudeReference, SMPCAutopilot, reference_state


def test_reference_state_replaces_u_h_phi_and_carries_the_turn_rates():
    # a coordinated turn at 0.2 rad bank and 14 m/s: omega = g tan(phi) / V
    omega = 9.80665 * np.tan(0.2) / 14.0
    r = reference_state(np.array([13.0, 0.1, 0.1, 0.0, 100.0]), ("u", "alpha", "theta", "q", "h"),
                        AttitudeReference(14.0, 120.0, 0.2))
    np.testing.assert_allclose(r, [14.0, 0.1, 0.1, omega * np.sin(0.2), 120.0], rtol=1e-12)
    r = reference_state(np.zeros(4), ("v", "p", "r", "phi"), AttitudeReference(14.0, 120.0, 0.2),
                        phi_rate_ref_radps=0.05)
    np.testing.assert_allclose(r, [0, 0.05, omega * np.cos(0.2), 0.2], rtol=1e-12)
    # wings level: no rates
    r = reference_state(np.zeros(4), ("v", "p", "r", "phi"), AttitudeReference(14.0, 120.0, 0.0))
    assert np.array_equal(r, [0, 0, 0, 0])


def test_step_at_trim_returns_trim_and_records(small_design):
    ap = SMPCAutopilot(small_design)
    L, T = small_design.longitudinal, small_design.lateral
    out = ap.step(L.x_trim, T.x_trim, AttitudeReference(L.x_trim[0], L.x_trim[4], 0.0))
    assert np.isclose(out.command.throttle, L.u_trim[0], atol=1e-6)
    assert np.isclose(out.command.elevator, L.u_trim[1], atol=1e-6)
    assert np.isclose(out.command.aileron, T.u_trim[0], atol=1e-6)
    assert not out.longitudinal.fallback and out.longitudinal.iterations > 0
    assert out.longitudinal.solve_time_s > 0 and ap.period_s == 0.1


def test_policy_is_K_dx_plus_v0(small_design):
    ap = SMPCAutopilot(small_design, backend="daqp")
    L, T = small_design.longitudinal, small_design.lateral
    x = L.x_trim.copy()
    x[4] += 0.1
    out = ap.step(x, T.x_trim, AttitudeReference(L.x_trim[0], L.x_trim[4], 0.0))
    from smpc_autopilot.qp import LoopQP
    v = LoopQP(L, "daqp").solve(x - L.x_trim).v
    du = L.K @ (x - L.x_trim) + v[:2]
    assert np.allclose([out.command.throttle, out.command.elevator], L.u_trim + du, atol=1e-9)


def test_far_state_falls_back_saturated_and_counts(small_design):
    ap = SMPCAutopilot(small_design)
    L, T = small_design.longitudinal, small_design.lateral
    x = L.x_trim.copy()
    x[0] -= 8.0            # far outside the box: QP infeasible / outside the domain
    xl = T.x_trim.copy()
    xl[3] = 1.0
    for _ in range(3):
        out = ap.step(x, xl, AttitudeReference(L.x_trim[0], L.x_trim[4], 0.0))
    assert out.longitudinal.fallback and out.lateral.fallback
    assert ap.fallback_counts == {"longitudinal": 3, "lateral": 3, "steps": 3}
    c = out.command
    assert 0.0 <= c.throttle <= 1.0 and abs(c.elevator) <= 0.2 and abs(c.aileron) <= 0.2
    assert c.aileron == -0.2     # phi 1 rad too high: full opposite aileron (K_phi < 0)
