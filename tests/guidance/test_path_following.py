"""L1 and NPFG against closed-form cases, their feasibility logic, and the paths.

The laws are flown by a point mass that turns exactly as commanded, ``dpsi/dt = a / v_A``,
with ground velocity ``v_A (cos psi, sin psi) + w`` (RK4, the law evaluated at every stage),
so the only dynamics are the law's own. About a straight line a small offset then decays as
``e'' + 2 zeta omega e' + omega**2 e = 0``; the fit of ``e''`` on ``(e', e)`` from the
flown samples must give the designed period ``2 pi / omega`` and damping ``zeta``.
"""

import math

import numpy as np
import pytest

from guidance.cross_track import Leg
from guidance.path_following import (CirclePath, L1Settings, LinePath, NPFGSettings,
                                     VehicleState, bearing_feasibility, l1_distance_m,
                                     l1_lateral_acceleration, npfg_lateral_acceleration,
                                     track_error_bound_m)
from guidance.settings import SettingsError

L1 = L1Settings()
NPFG = NPFGSettings()


def _l1(path, state):
    return l1_lateral_acceleration(path, state, L1)


def _npfg(path, state):
    return npfg_lateral_acceleration(path, state, NPFG)


def _state(north, east, psi, v_a, wind=(0.0, 0.0)):
    return VehicleState(north, east, v_a * math.cos(psi) + wind[0],
                        v_a * math.sin(psi) + wind[1], psi, v_a, wind[0], wind[1])


def fly_point_mass(law, path, north, east, psi, v_a, *, wind=(0.0, 0.0), duration_s=60.0,
                   dt=0.01):
    """Samples ``(t, north, east, psi, a)`` of the point mass flown by ``law`` (RK4)."""

    def rates(n, e, p):
        a = law(path, _state(n, e, p, v_a, wind)).acceleration_mps2
        return (v_a * math.cos(p) + wind[0], v_a * math.sin(p) + wind[1], a / v_a), a

    rows = []
    for k in range(int(round(duration_s / dt)) + 1):
        (dn1, de1, dp1), a = rates(north, east, psi)
        rows.append((k * dt, north, east, psi, a))
        (dn2, de2, dp2), _ = rates(north + 0.5 * dt * dn1, east + 0.5 * dt * de1,
                                   psi + 0.5 * dt * dp1)
        (dn3, de3, dp3), _ = rates(north + 0.5 * dt * dn2, east + 0.5 * dt * de2,
                                   psi + 0.5 * dt * dp2)
        (dn4, de4, dp4), _ = rates(north + dt * dn3, east + dt * de3, psi + dt * dp3)
        north += dt / 6 * (dn1 + 2 * dn2 + 2 * dn3 + dn4)
        east += dt / 6 * (de1 + 2 * de2 + 2 * de3 + de4)
        psi += dt / 6 * (dp1 + 2 * dp2 + 2 * dp3 + dp4)
    return np.array(rows)


def fitted_period_and_damping(samples, leg: Leg, v_a: float):
    """Least squares of ``e'' = c1 e' + c0 e`` on the flown samples (still air):
    ``e = cte``, ``e' = V sin(psi - chi)``, ``e'' = a cos(psi - chi)``; returns
    ``(2 pi / omega, zeta)`` with ``omega**2 = -c0``, ``2 zeta omega = -c1``."""
    _, north, east, psi, accel = samples.T
    rel = psi - leg.course_rad
    e = np.array([leg.cross_track_m(n, x) for n, x in zip(north, east)])
    de = v_a * np.sin(rel)
    dde = accel * np.cos(rel)
    (c1, c0), *_ = np.linalg.lstsq(np.column_stack([de, e]), dde, rcond=None)
    omega = math.sqrt(-c0)
    return 2.0 * math.pi / omega, -c1 / (2.0 * omega)


LEG = Leg(0.0, 0.0, 0.0, 5000.0)  # due east


@pytest.mark.parametrize("speed", [9.45, 13.5, 17.55])
@pytest.mark.parametrize("law,settings", [(_l1, L1), (_npfg, NPFG)], ids=["l1", "npfg"])
def test_a_lateral_offset_decays_with_the_designed_period_and_damping(law, settings, speed):
    # 1 m right of the eastbound leg (south of it), on its course
    samples = fly_point_mass(law, LinePath(LEG), -1.0, 0.0, LEG.course_rad, speed,
                             duration_s=2.0 * settings.period_s)
    period, damping = fitted_period_and_damping(samples, LEG, speed)
    assert period == pytest.approx(settings.period_s, rel=0.01)
    assert damping == pytest.approx(settings.damping, rel=0.01)
    # and the response is the second-order one: its overshoot exp(-pi zeta / sqrt(1 - z^2))
    e = np.array([LEG.cross_track_m(n, x) for n, x in samples[:, 1:3]])
    assert e[0] == pytest.approx(1.0)
    z = settings.damping
    assert -e.min() == pytest.approx(math.exp(-math.pi * z / math.sqrt(1 - z * z)), rel=0.05)


def test_park_gain_two_is_damping_one_over_root_two():
    """K = 4 zeta^2 = 2 is Park, Deyst & How's own law: damping 0.707, and the fit tells
    it from ArduPlane's 0.75 (the test above can fail)."""
    park = L1Settings(damping=1.0 / math.sqrt(2.0), period_s=20.0)
    assert park.gain == pytest.approx(2.0)
    samples = fly_point_mass(lambda p, s: l1_lateral_acceleration(p, s, park), LinePath(LEG),
                             1.0, 0.0, LEG.course_rad, 13.5, duration_s=40.0)
    _, damping = fitted_period_and_damping(samples, LEG, 13.5)
    assert damping == pytest.approx(0.7071, rel=0.01)
    assert abs(damping - L1.damping) > 0.03


def test_l1_distance_is_zeta_period_speed_over_pi():
    assert l1_distance_m(L1, 13.5) == pytest.approx(0.75 * 20.0 * 13.5 / math.pi)
    assert l1_distance_m(L1, 13.5) == pytest.approx(64.46, abs=0.01)
    assert l1_distance_m(L1, 0.0) == l1_distance_m(L1, 1.0)  # floored, never zero


@pytest.mark.parametrize("radius", [40.0, 80.0, 250.0])
@pytest.mark.parametrize("direction", [1, -1])
@pytest.mark.parametrize("law", [_l1, _npfg], ids=["l1", "npfg"])
@pytest.mark.parametrize("speed", [10.0, 13.5])
def test_on_a_circle_the_demand_is_v_squared_over_r(law, radius, direction, speed):
    """On the circle, flying along its tangent in still air: a = s V^2 / R, whichever way
    round, at several points of it."""
    circle = CirclePath(30.0, -20.0, radius, direction)
    for angle in (0.3, 2.0, -2.5):
        north = 30.0 + radius * math.cos(angle)
        east = -20.0 + radius * math.sin(angle)
        psi = angle + direction * math.pi / 2  # the tangent of travel
        a = law(circle, _state(north, east, psi, speed)).acceleration_mps2
        assert a == pytest.approx(direction * speed ** 2 / radius, rel=1e-9)


@pytest.mark.parametrize("law", [_l1, _npfg], ids=["l1", "npfg"])
def test_a_circle_is_joined_and_held(law):
    """From 20 m outside, the law settles on the circle (|e| < 0.1 m after 3 periods)."""
    circle = CirclePath(0.0, 0.0, 150.0, 1)
    samples = fly_point_mass(law, circle, 170.0, 0.0, math.pi / 2, 13.5, duration_s=90.0)
    radii = np.hypot(samples[:, 1], samples[:, 2])
    assert np.max(np.abs(radii[-1000:] - 150.0)) < 0.1


@pytest.mark.slow
def test_npfg_holds_a_circle_in_wind_with_its_feedforward():
    """In 5 m/s of wind the ground track stays on the circle: the feedforward
    ``v_A kappa_p V_Gt (1 + w_t / V_At)`` gives the heading rate the wind asks for."""
    circle = CirclePath(0.0, 0.0, 200.0, -1)
    wind = (3.0, -4.0)
    samples = fly_point_mass(_npfg, circle, 200.0, 0.0, -math.pi / 2, 13.5, wind=wind,
                             duration_s=150.0)
    radii = np.hypot(samples[:, 1], samples[:, 2])
    assert np.max(np.abs(radii[-5000:] - 200.0)) < 0.5


def test_l1_needs_no_wind_estimate_on_a_line():
    """L1 steers the ground velocity: in a 6 m/s crosswind it settles on the line with the
    heading crabbed into the wind by asin(w / V) (to the right of an eastbound course for
    a wind toward north)."""
    wind = (6.0, 0.0)  # toward north, across the eastbound leg
    samples = fly_point_mass(_l1, LinePath(LEG), -10.0, 0.0, LEG.course_rad, 13.5, wind=wind,
                             duration_s=120.0)
    north, psi = samples[-1, 1], samples[-1, 3]
    assert abs(north) < 0.05
    assert psi - LEG.course_rad == pytest.approx(math.asin(6.0 / 13.5), abs=1e-3)


def test_bearing_feasibility():
    buffer = NPFG.airspeed_buffer_mps
    f = bearing_feasibility
    assert f(3.0, -3.0, 13.5, 4.5, buffer) == 1.0  # light wind: every bearing
    assert f(0.0, 12.0, 10.0, 12.0, buffer) == 1.0  # straight downwind in excess wind
    assert f(0.0, -12.0, 10.0, 12.0, buffer) == 0.0  # upwind in excess wind
    assert f(11.0, 5.0, 10.0, 12.1, buffer) == 0.0  # crosswind above the airspeed
    # within the buffer it falls smoothly: sin^2(pi/2 * (v - w') / dv)
    assert f(0.0, -9.0, 10.0, 9.0, buffer) == pytest.approx(
        math.sin(0.5 * math.pi * 1.0 / buffer) ** 2)


def test_npfg_does_not_run_away_in_wind_above_its_airspeed():
    """12 m/s of wind against a leg flown at 10 m/s: NPFG keeps the nose into the wind and
    drifts back at the least ground speed, 2 m/s (Stastny & Siegwart's point), instead of
    turning downwind."""
    wind = (0.0, -12.0)  # toward west, the leg is eastbound
    start = dict(north=0.0, east=0.0, psi=LEG.course_rad, v_a=10.0, wind=wind,
                 duration_s=60.0)
    samples = fly_point_mass(_npfg, LinePath(LEG), **start)
    heading_error = np.abs(np.angle(np.exp(1j * (samples[:, 3] - LEG.course_rad))))
    assert np.max(heading_error) < math.radians(1.0)
    assert samples[-1, 2] == pytest.approx(-2.0 * 60.0, rel=0.01)


def test_npfg_infeasible_reference_points_into_the_wind():
    """Off track in excess wind the bearing is infeasible and the air-velocity reference
    is the infeasible one, nose into the wind: its course reference is upwind."""
    wind = (0.0, -12.0)
    command = _npfg(LinePath(LEG), _state(30.0, 0.0, 0.0, 10.0, wind))
    assert command.feasibility < 1.0
    # upwind is east (course pi/2); the reference leans toward the line (south, to the right)
    assert 0.0 < command.course_ref_rad - math.pi / 2 < math.radians(60.0)


def test_track_error_bound_and_its_low_speed_form():
    tb = NPFG.time_constant_s
    assert tb == pytest.approx(7.0)
    assert track_error_bound_m(13.5, tb) == pytest.approx(94.5)
    assert track_error_bound_m(1.0, tb) == pytest.approx(tb)
    assert track_error_bound_m(0.0, tb) == pytest.approx(0.5 * tb)  # positive at rest
    assert NPFG.p_gain_per_s == pytest.approx(4 * math.pi * 0.7 / 10.0)


def test_l1_point_on_a_line_and_its_intercept_cap():
    path = LinePath(LEG)
    l1 = 50.0
    n, e = path.l1_point(30.0, 100.0, l1, math.radians(45.0))  # 30 m left of the line
    assert n == pytest.approx(0.0)
    assert e == pytest.approx(100.0 + math.sqrt(50.0 ** 2 - 30.0 ** 2))
    n, e = path.l1_point(-45.0, 100.0, l1, math.radians(45.0))  # beyond L1 sin 45 deg
    assert (n, e) == pytest.approx((0.0, 145.0))
    n, e = path.l1_point(-200.0, 100.0, l1, math.radians(45.0))  # beyond L1: still 45 deg
    assert (n, e) == pytest.approx((0.0, 300.0))


def test_circle_point_signs():
    right = CirclePath(0.0, 0.0, 100.0, 1)  # clockwise
    point = right.point(110.0, 0.0)  # 10 m outside, at the north of the circle
    assert point.track_error_m == pytest.approx(-10.0)  # outside is left of a right turn
    assert (point.tangent_north, point.tangent_east) == pytest.approx((0.0, 1.0))
    assert point.curvature_1pm == pytest.approx(0.01)
    left = CirclePath(0.0, 0.0, 100.0, -1)
    point = left.point(110.0, 0.0)
    assert point.track_error_m == pytest.approx(10.0)
    assert (point.tangent_north, point.tangent_east) == pytest.approx((0.0, -1.0))
    with pytest.raises(ValueError):
        CirclePath(0.0, 0.0, 0.0)


@pytest.mark.parametrize("cls,field,value", [
    (L1Settings, "period_s", 0.0), (L1Settings, "damping", -0.1), (L1Settings, "damping", 2.0),
    (L1Settings, "max_intercept_deg", 90.0), (NPFGSettings, "period_s", -1.0),
    (NPFGSettings, "switch_distance_multiplier", 1.5),
    (NPFGSettings, "airspeed_buffer_mps", 0.0), (NPFGSettings, "damping", float("nan")),
])
def test_settings_ranges(cls, field, value):
    with pytest.raises(SettingsError, match=field):
        cls(**{field: value})
