"""The paper's battery equation against hand calculations."""

import math

import pytest

from aircraft.battery import Battery, BatteryParameters

OMEGA0 = 7562.8 * 2 * math.pi / 60  # 791.97 rad/s


def test_total_energy_is_37_watt_hours():
    assert BatteryParameters().total_energy_j == pytest.approx(37.0 * 3600.0)


def test_paper_model_by_hand():
    cells = Battery(BatteryParameters(model="paper"))
    tau, omega = 0.03, 700.0
    # I = I0 + (I_ST - I0)/tau_ST * tau = 0.8 + 388.7 / 14.9 * 0.03
    current = 0.8 + 388.7 / 14.9 * 0.03
    # V = (omega - r1 tau) V0 / omega0 with r1 = -omega0 / tau_ST
    voltage = (700.0 + OMEGA0 / 14.9 * 0.03) * 7.4 / OMEGA0
    assert cells.electric(tau, omega) == pytest.approx((current, voltage), rel=1e-12)
    assert current == pytest.approx(1.58262, rel=1e-5)
    assert voltage == pytest.approx(6.55556, rel=1e-5)


def test_consistent_model_uses_equal_torque_and_emf_constants():
    cells = Battery(BatteryParameters(model="consistent"))
    tau, omega = 0.03, 700.0
    kt = 7.4 / OMEGA0  # V s/rad = N m/A
    current, voltage = cells.electric(tau, omega)
    assert current == pytest.approx(0.8 + tau / kt, rel=1e-12)
    # electric power exceeds shaft power by the no-load and winding losses
    assert current * voltage > tau * omega


def test_energy_integration_by_hand():
    parameters = BatteryParameters(model="paper")
    cells = Battery(parameters)
    current, voltage = cells.electric(0.03, 700.0)
    for _ in range(1000):
        cells.step(0.03, 700.0, 0.01)  # 10 s
    used_j = voltage * current * 10.0 / 0.85
    assert parameters.total_energy_j - cells.energy_j == pytest.approx(used_j, rel=1e-9)
    assert cells.soc_pct == pytest.approx(100.0 * (1 - used_j / 133200.0), rel=1e-12)
    assert (cells.current_a, cells.voltage_v) == (current, voltage)


def test_windmilling_draws_only_the_no_load_current():
    cells = Battery()
    current, _ = cells.electric(-0.01, 500.0)
    assert current == pytest.approx(0.8)


@pytest.mark.parametrize("field, value", [("model", "lead-acid"), ("efficiency", 0.0),
                                          ("capacity_mah", -1.0)])
def test_bad_parameters_are_rejected(field, value):
    with pytest.raises(ValueError, match=field if field != "model" else "battery model"):
        BatteryParameters(**{field: value})


def test_block_integration_equals_step_by_step():
    """Battery.integrate over a block is the sum of Battery.step over its steps."""
    import numpy as np

    from aircraft.battery import Battery

    rng = np.random.default_rng(3)
    torques = rng.uniform(-0.01, 0.08, 50)          # includes windmilling (no current)
    speeds = rng.uniform(600.0, 900.0, 50)
    one, block = Battery(), Battery()
    for t, w in zip(torques, speeds):
        one.step(float(t), float(w), 0.01)
    block.integrate(torques, speeds, 0.01)
    assert abs(one.energy_j - block.energy_j) < 1e-9 * one.parameters.total_energy_j
    assert one.energy_j < one.parameters.total_energy_j
    assert (block.current_a, block.voltage_v) == pytest.approx((one.current_a, one.voltage_v))
    # the plant's readings as JSBSim gives them: lb ft (the propeller's torque is negative
    # while it draws power) and rpm
    from aircraft import properties as P

    raw = Battery()
    raw.integrate([-t / P.NM_PER_FTLB for t in torques], [w / P.RPM_TO_RADPS for w in speeds],
                  0.01, -P.NM_PER_FTLB, P.RPM_TO_RADPS)
    assert raw.energy_j == pytest.approx(block.energy_j, rel=1e-12)
    assert (raw.current_a, raw.voltage_v) == pytest.approx((block.current_a, block.voltage_v))
