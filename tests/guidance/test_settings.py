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


def test_toml_round_trip(tmp_path):
    settings = GuidanceSettings(proximity_radius_m=25.0, wind_correction=False)
    path = tmp_path / "guidance.toml"
    path.write_text(settings.to_toml())
    assert GuidanceSettings.from_toml(path) == settings


def test_toml_missing_keys_default(tmp_path):
    path = tmp_path / "g.toml"
    path.write_text("airspeed_mps = 15.0\n")
    assert GuidanceSettings.from_toml(path) == GuidanceSettings(airspeed_mps=15.0,
                                                                turn_rate_limit_dps=20.0)


def test_toml_unknown_key_is_an_error(tmp_path):
    path = tmp_path / "g.toml"
    path.write_text("airspeed_mps = 15.0\nproximity_radius = 20.0\n")
    with pytest.raises(SettingsError) as info:
        GuidanceSettings.from_toml(path)
    message = str(info.value)
    assert "\n" not in message and str(path) in message and "proximity_radius" in message


@pytest.mark.parametrize("text, words", [
    ("airspeed_mps = \n", "invalid TOML"),
    ("airspeed_mps = -3.0\n", "airspeed_mps"),
    ("bank_limit_deg = \"thirty\"\n", "bank_limit_deg"),
])
def test_toml_bad_values_name_file_and_problem(tmp_path, text, words):
    path = tmp_path / "g.toml"
    path.write_text(text)
    with pytest.raises(SettingsError) as info:
        GuidanceSettings.from_toml(path)
    assert str(path) in str(info.value) and words in str(info.value)
    assert "\n" not in str(info.value)


def test_missing_file(tmp_path):
    with pytest.raises(SettingsError, match="cannot read"):
        GuidanceSettings.from_toml(tmp_path / "none.toml")
