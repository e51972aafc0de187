"""Heading PID: sign, one wrap across +-180 deg, bank and bank-rate limits, no wind-up."""

import math

import pytest

from guidance.heading_loop import HeadingLoop
from guidance.settings import GuidanceSettings

SETTINGS = GuidanceSettings()
DEG = math.pi / 180


def test_a_heading_to_the_right_banks_right():
    loop = HeadingLoop(SETTINGS)
    assert loop.update(10 * DEG, 0.0) > 0
    loop.reset()
    assert loop.update(-10 * DEG, 0.0) < 0


def test_error_is_wrapped_across_the_seam():
    """psi_ref 179 deg, psi -179 deg: 2 deg to the left, not 358 to the right."""
    settings = GuidanceSettings(bank_rate_limit_dps=1000.0)  # no rate limit in the way
    loop = HeadingLoop(settings, feedforward=False)
    phi = loop.update(179 * DEG, -179 * DEG)
    assert phi == pytest.approx(-2 * DEG * settings.heading_kp
                                + settings.heading_ki_per_s * (-2 * DEG) * 0.1, rel=1e-9)


def test_no_derivative_kick_when_the_error_crosses_the_seam():
    loop = HeadingLoop(SETTINGS, feedforward=False)
    loop.update(179.5 * DEG, 0.0)
    loop.reset(loop.phi_ref_rad)
    loop.update(0.0, -179.9 * DEG)   # error -179.9 deg
    first = loop.phi_ref_rad
    loop.update(0.0, 179.9 * DEG)    # error +179.9: wrapped change is 0.2 deg, not 359.8
    assert abs(loop.phi_ref_rad - first) <= math.radians(SETTINGS.bank_rate_limit_dps) * 0.1


def test_bank_and_bank_rate_limits():
    loop = HeadingLoop(SETTINGS)
    step = math.radians(SETTINGS.bank_rate_limit_dps) * 0.1
    previous = 0.0
    for _ in range(100):
        phi = loop.update(math.pi / 2, 0.0, math.radians(20.0))
        assert abs(phi) <= math.radians(SETTINGS.bank_limit_deg) + 1e-12
        assert abs(phi - previous) <= step + 1e-12
        previous = phi
    assert phi == pytest.approx(math.radians(SETTINGS.bank_limit_deg))


def test_no_integrator_wind_up_while_saturated():
    loop = HeadingLoop(SETTINGS)
    for _ in range(600):  # a minute saturated at the bank limit
        loop.update(math.pi / 2, 0.0)
    loop.update(0.0, 0.0)
    for _ in range(30):
        phi = loop.update(0.0, 0.0)
    assert abs(phi) < math.radians(1.0)


def test_feedforward_is_the_coordinated_turn_bank():
    loop = HeadingLoop(SETTINGS)
    rate = math.radians(20.0)
    for _ in range(50):
        phi = loop.update(0.0, 0.0, rate)
    assert phi == pytest.approx(math.atan(13.5 * rate / 9.80665), rel=1e-6)
