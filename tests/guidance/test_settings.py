import dataclasses
import math

import pytest

from guidance.settings import GuidanceSettings, SettingsError


def test_defaults_are_the_mh850_cruise_point():
    s = GuidanceSettings()
    assert (s.airspeed_mps, s.altitude_m, s.proximity_radius_m) == (13.5, 100.0, 20.0)
    assert s.bank_limit_deg == 30.0
    # turn radius at 13.5 m/s and 30 deg bank: V^2 / (g tan 30) = 32.2 m
    assert s.min_turn_radius_m == pytest.approx(13.5 ** 2 / (9.80665 * math.tan(math.pi / 6)))
    assert s.min_turn_radius_m == pytest.approx(32.2, abs=0.05)
    assert s.turn_radius_m == pytest.approx(13.5 / math.radians(20.0))


def test_frozen():
    with pytest.raises(dataclasses.FrozenInstanceError):
        GuidanceSettings().airspeed_mps = 10.0


@pytest.mark.parametrize("changes, field", [
    ({"airspeed_mps": 0.0}, "airspeed_mps"),
    ({"proximity_radius_m": -1.0}, "proximity_radius_m"),
    ({"max_intercept_deg": 90.0}, "max_intercept_deg"),
    ({"bank_limit_deg": 0.0}, "bank_limit_deg"),
    ({"max_acceptable_cte_m": 25.0}, "max_acceptable_cte_m"),
    ({"turn_rate_limit_dps": 30.0}, "turn_rate_limit_dps"),  # > g tan(30)/V = 24 deg/s
    ({"airspeed_mps": float("nan")}, "airspeed_mps"),
    ({"airspeed_mps": "fast"}, "airspeed_mps"),
    ({"wind_correction": 1}, "wind_correction"),
    ({"lead_delay_gain": 1.5}, "lead_delay_gain"),
    ({"lead_delay_s": -3.0}, "lead_delay_s"),
    ({"lead_turns": "yes"}, "lead_turns"),
])
def test_out_of_range_is_an_error_naming_the_field(changes, field):
    with pytest.raises(SettingsError, match=field):
        GuidanceSettings(**changes)
