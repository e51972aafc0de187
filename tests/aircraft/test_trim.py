"""Calibration targets of the MH850 model (issue: trim, power, endurance, envelope)."""

import itertools
import math

import pytest

from aircraft.battery import BatteryParameters
from aircraft.model import ModelScales, load_fdm
from aircraft.trim import TrimError, trim_wings_level


@pytest.fixture(scope="module")
def nominal():
    return trim_wings_level(load_fdm(), airspeed_mps=13.5, altitude_m=100.0)


def test_trim_alpha_matches_the_paper(nominal):
    assert nominal.alpha_deg == pytest.approx(5.18, abs=0.3)
    assert nominal.theta_rad == nominal.alpha_rad  # level flight: flight-path angle 0
    assert nominal.residual_max < 1e-7


def test_level_flight_needs_about_45_percent_power(nominal):
    assert 0.35 <= nominal.motor_power_fraction <= 0.55
    assert nominal.shaft_power_w == pytest.approx(
        nominal.motor_power_fraction * nominal.max_shaft_power_w, rel=1e-9)


def test_endurance_is_70_minutes(nominal):
    assert nominal.endurance_min == pytest.approx(70.0, rel=0.15)
    # endurance = E / (V I / eta): recompute from the reported electric power
    energy_j = 5.0 * 3600.0 * 7.4
    assert nominal.endurance_min == pytest.approx(
        energy_j * 0.85 / nominal.electric_power_w / 60.0, rel=1e-9)


def test_paper_battery_model_draws_less_than_shaft_power(nominal):
    paper = trim_wings_level(load_fdm(), 13.5, 100.0, BatteryParameters(model="paper"))
    # the paper's torque constant is 4.1x its back-EMF constant: it draws far less than
    # the shaft power delivered, hence a longer (unphysical) endurance
    assert paper.electric_power_w < nominal.shaft_power_w < nominal.electric_power_w
    assert paper.endurance_min > 1.5 * nominal.endurance_min


def test_elevon_trims_near_neutral_with_margin(nominal):
    assert abs(nominal.elevator) < 0.1  # of the +-0.2 authority
    assert abs(nominal.alpha_rad - 0.0904) < 0.006


@pytest.mark.parametrize("mass, speed, inertia",
                         list(itertools.product((0.7, 1.3), (0.7, 1.3), (0.7, 1.3))))
def test_trim_over_the_campaign_envelope(mass, speed, inertia):
    result = trim_wings_level(load_fdm(ModelScales(mass, inertia)), 13.5 * speed, 100.0)
    assert 0.0 < result.throttle < 1.0
    assert abs(result.elevator) < 0.2
    assert result.alpha_rad < math.radians(18.0)
    assert result.mass_kg == pytest.approx(0.8 * mass, rel=1e-6)


def test_impossible_trim_is_a_clear_error():
    with pytest.raises(TrimError, match="no wings-level trim at 40.00 m/s"):
        trim_wings_level(load_fdm(), airspeed_mps=40.0, altitude_m=100.0)
