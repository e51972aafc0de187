"""The kinematic aircraft against closed forms: a steady turn, wind drift, roll lag."""

import math

import pytest

from guidance.kinematic import KinematicAircraft, crosswind


def test_steady_turn_radius_is_v2_over_g_tan_phi():
    bank = math.radians(30.0)
    aircraft = KinematicAircraft(0.0, 0.0, 100.0, 0.0, roll_time_constant_s=1e-3)
    aircraft.bank_rad = bank
    points = []
    for _ in range(200):
        aircraft.advance(bank, 100.0, 0.1)
        points.append((aircraft.north_m, aircraft.east_m))
    radius = 13.5 ** 2 / (9.80665 * math.tan(bank))  # 32.2 m
    # a right turn from north: the centre is east of the start
    for north, east in points:
        assert math.hypot(north, east - radius) == pytest.approx(radius, abs=0.01)
    period = 2 * math.pi * radius / 13.5
    turned = math.remainder(aircraft.heading_rad - 0.0, 2 * math.pi)
    assert turned == pytest.approx(math.remainder(20.0 / period * 2 * math.pi, 2 * math.pi),
                                   abs=1e-6)


def test_wind_drifts_the_track():
    aircraft = KinematicAircraft(0.0, 0.0, 100.0, 0.0, wind_mps=(0.0, 1.0))
    aircraft.advance(0.0, 100.0, 10.0)
    assert (aircraft.north_m, aircraft.east_m) == pytest.approx((135.0, 10.0))
    nav = aircraft.nav_state()
    assert (nav.v_north_mps, nav.v_east_mps, nav.airspeed_mps) == pytest.approx((13.5, 1.0, 13.5))


def test_first_order_roll():
    aircraft = KinematicAircraft(roll_time_constant_s=0.3)
    aircraft.advance(0.2, 100.0, 0.3)
    assert aircraft.bank_rad == pytest.approx(0.2 * (1 - math.exp(-1.0)), rel=1e-9)


def test_crosswind_is_across_the_first_leg():
    legs = [(0.0, 0.0, 100.0), (0.0, 100.0, 100.0)]  # due east
    assert crosswind(legs, 1.0) == pytest.approx((1.0, 0.0))  # toward the north, its left
