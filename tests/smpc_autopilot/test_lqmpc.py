import numpy as np
import pytest

from smpc_autopilot.autopilot import AttitudeReference
from smpc_autopilot.lqmpc import LQMPCAutopilot
from smpc_autopilot.settings import SMPCSettings

from .synthetic_models import synthetic_linearize


@pytest.mark.parametrize("dt", [0.1, 0.01])
def test_lqmpc_interface_and_regulation(dt):
    ap = LQMPCAutopilot(SMPCSettings(horizon_steps=6), synthetic_linearize, dt_s=dt, backend="daqp")
    assert ap.period_s == dt
    L, T = ap.longitudinal, ap.lateral
    assert L.dt_s == dt and np.all(np.abs(np.linalg.eigvals(L.A_grid[0] + L.B_grid[0] @ L.K)) < 1)
    x, xl = L.x_trim.copy(), T.x_trim.copy()
    x[4] += 1.0
    xl[3] = 0.05
    ref = AttitudeReference(L.x_trim[0], L.x_trim[4], 0.0)
    for _ in range(int(round(20.0 / dt))):
        out = ap.step(x, xl, ref)
        u = np.array([out.command.throttle, out.command.elevator])
        x = L.x_trim + L.A_grid[0] @ (x - L.x_trim) + L.B_grid[0] @ (u - L.u_trim)
        xl = T.x_trim + T.A_grid[0] @ (xl - T.x_trim) + T.B_grid[0] @ (np.array([out.command.aileron]) - T.u_trim)
    assert abs(x[4] - L.x_trim[4]) < 0.05 and abs(xl[3]) < 0.005
    assert ap.fallback_counts["longitudinal"] == 0


def test_lqmpc_rejects_other_sample_times():
    with pytest.raises(ValueError, match="dt_s"):
        LQMPCAutopilot(SMPCSettings(), synthetic_linearize, dt_s=0.05)
