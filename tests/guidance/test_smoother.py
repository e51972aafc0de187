"""Reference smoother: the heading reference respects the turn-rate and turn-acceleration
limits and settles without overshoot; airspeed and altitude are rate-limited."""

import math

import numpy as np
import pytest

from guidance.angles import wrap_pi
from guidance.settings import GuidanceSettings
from guidance.smoother import ReferenceSmoother

SETTINGS = GuidanceSettings()


def run(smoother, steps, *, heading, to_go=None, airspeed=13.5, altitude=0.0):
    history = []
    for _ in range(steps):
        smoother.step(airspeed, altitude, heading, None if to_go is None else to_go(smoother))
        history.append((smoother.heading_rad, smoother.turn_rate_radps, smoother.airspeed_mps,
                        smoother.altitude_m))
    return np.array(history)


@pytest.mark.parametrize("target_deg", [5.0, 30.0, 90.0, 179.0, -120.0])
def test_heading_limits_and_no_overshoot(target_deg):
    smoother = ReferenceSmoother(SETTINGS)
    smoother.reset(13.5, 100.0, 0.0)
    target = math.radians(target_deg)
    h = run(smoother, 300, heading=target)
    rate = h[:, 1]
    r_max = math.radians(SETTINGS.turn_rate_limit_dps)
    a_max = smoother.turn_acceleration_limit_radps2
    assert np.max(np.abs(rate)) <= r_max + 1e-12
    assert np.max(np.abs(np.diff(np.concatenate([[0.0], rate])))) <= a_max * 0.1 + 1e-12
    # a_max is the bank-rate limit seen through a coordinated turn: (g / V) p_max
    assert a_max == pytest.approx(9.80665 / 13.5 * math.radians(SETTINGS.bank_rate_limit_dps))
    error = np.array([wrap_pi(target - x) for x in h[:, 0]])
    assert np.all(error * math.copysign(1.0, target) >= -1e-9)  # never past the target
    assert abs(error[-1]) < math.radians(0.01)


def test_a_90_deg_turn_at_the_rate_limit():
    smoother = ReferenceSmoother(SETTINGS)
    smoother.reset(13.5, 100.0, 0.0)
    h = run(smoother, 150, heading=math.pi / 2)
    assert np.isclose(np.max(h[:, 1]), math.radians(20.0))
    done = np.flatnonzero(np.abs(h[:, 0] - math.pi / 2) < math.radians(1.0))[0] * 0.1
    # 4.5 s at 20 deg/s, plus the time to reach and lose the rate at a_max
    assert 4.5 < done < 9.0


def test_forced_direction_turns_the_long_way():
    smoother = ReferenceSmoother(SETTINGS)
    smoother.reset(13.5, 100.0, 0.0)
    swept = [0.0]

    def to_go(s):
        return math.radians(270.0) - swept[0]

    last = smoother.heading_rad
    for _ in range(400):
        smoother.step(13.5, 100.0, 0.0, to_go(smoother))
        swept[0] += wrap_pi(smoother.heading_rad - last)
        last = smoother.heading_rad
    assert swept[0] == pytest.approx(math.radians(270.0), abs=1e-3)
    assert smoother.heading_rad == pytest.approx(-math.pi / 2, abs=1e-3)


def test_airspeed_and_altitude_rate_limits():
    smoother = ReferenceSmoother(SETTINGS)
    smoother.reset(13.5, 100.0, 0.0)
    h = run(smoother, 100, heading=0.0, airspeed=15.5, altitude=110.0)
    assert np.max(np.diff(h[:, 2])) <= SETTINGS.airspeed_rate_limit_mps2 * 0.1 + 1e-12
    assert np.max(np.diff(h[:, 3])) <= SETTINGS.climb_rate_limit_mps * 0.1 + 1e-12
    assert h[-1, 2] == pytest.approx(15.5) and h[-1, 3] == pytest.approx(110.0)
    assert h[19, 2] == pytest.approx(13.5 + 20 * 0.05)  # 0.5 m/s^2
