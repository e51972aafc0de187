"""Turn planning: predictions land on the line, the executed turn is the predicted one, the
right shape is picked (plain turn, "S", the paddy field's bulb), and a plain turn from its
lead point lands on the next line."""

import math

import pytest

from guidance.angles import wrap_pi
from guidance.cross_track import Leg
from guidance.settings import GuidanceSettings
from guidance.smoother import ReferenceSmoother
from guidance.lead_turns import lead_distance_m, single_turn
from guidance.turn_execution import PathOffset, TurnExecution
from guidance.turns import TurnModel, TurnPlan, TurnStart, plan_turn, predict_turn

SETTINGS = GuidanceSettings()
SMOOTHER = ReferenceSmoother(SETTINGS)
MODEL = TurnModel(SMOOTHER.turn_rate_limit_radps, SMOOTHER.turn_acceleration_limit_radps2,
                  0.1, 13.5)


def fly_plan(plan, north, east, heading, model=MODEL):
    """Execute a plan with the smoother, the aircraft exactly on the reference (the planner's
    model): returns the end position."""
    smoother = ReferenceSmoother(SETTINGS)
    smoother.reset(13.5, 100.0, heading)
    execution = TurnExecution(plan, smoother.heading_rad)
    flown = heading
    while (to_go := execution.to_go(smoother.heading_rad)) is not None:
        smoother.step(13.5, 100.0, 0.0, to_go)
        # the next period flown with the new reference, turning at its rate
        end = smoother.heading_rad + smoother.turn_rate_radps * 0.1
        mid = flown + 0.5 * wrap_pi(end - flown)
        north += (13.5 * math.cos(mid) + model.wind_north_mps) * 0.1
        east += (13.5 * math.sin(mid) + model.wind_east_mps) * 0.1
        flown = end
    return north, east


CORNERS = [
    # (name, aircraft north, east, heading; leg) - the aircraft 20 m before the corner
    ("90 deg left", 0.0, -20.0, math.pi / 2, Leg(0.0, 0.0, 400.0, 0.0)),
    ("45 deg right", -14.14, -14.14, math.pi / 4, Leg(0.0, 0.0, 0.0, 400.0)),
    ("135 deg left", 20.0, 0.0, math.pi, Leg(0.0, 0.0, 150.0, 150.0)),
    ("paddy reversal", -80.0, 91.0, math.pi / 2, Leg(-60.0, 110.0, -60.0, 0.0)),
]


@pytest.mark.parametrize("name, north, east, heading, leg", CORNERS, ids=[c[0] for c in CORNERS])
def test_plans_land_on_the_line_as_executed(name, north, east, heading, leg):
    plan = plan_turn(TurnStart(north, east, heading, 0.0), leg, MODEL, 1.0, leg.length_m - 20.0)
    assert abs(plan.end_cross_track_m) <= 1.0
    end = fly_plan(plan, north, east, heading)
    assert leg.cross_track_m(*end) == pytest.approx(plan.end_cross_track_m, abs=1e-6)
    predicted = predict_turn(north, east, heading, 0.0, plan.sweeps, MODEL)[:2]
    assert end == pytest.approx(predicted, abs=1e-9)
    assert leg.along_track_m(*end) <= leg.length_m - 20.0


def test_the_paddy_reversal_is_a_bulb():
    """Lines 20 m apart: first away from the next line (right, for a line to the left),
    about 55 deg, then back toward it through about 235 deg; it lands behind the line's
    start, so the whole line is flown."""
    north, east, heading, leg = CORNERS[3][1:]
    plan = plan_turn(TurnStart(north, east, heading, 0.0), leg, MODEL, 1.0, leg.length_m - 20.0)
    (s1, beta), (s2, gamma) = plan.sweeps
    assert (s1, s2) == (1, -1)
    assert 40 < math.degrees(beta) < 75 and 220 < math.degrees(gamma) < 255
    assert math.degrees(gamma - beta) == pytest.approx(180.0, abs=1.0)
    assert leg.along_track_m(*fly_plan(plan, north, east, heading)) < 0.0


def test_an_ordinary_corner_is_an_s():
    north, east, heading, leg = CORNERS[0][1:]
    plan = plan_turn(TurnStart(north, east, heading, 0.0), leg, MODEL, 1.0, leg.length_m - 20.0)
    (s1, beta), (s2, gamma) = plan.sweeps
    assert s1 == -1 and s2 == 1  # past the new course to the left, then back
    assert beta > math.pi / 2 and beta - gamma == pytest.approx(math.pi / 2, abs=0.02)


def test_a_turn_that_ends_short_of_the_line_is_a_single_turn():
    """The line 200 m to the right: turning onto its course ends short of it, and the
    straight-phase law intercepts it."""
    leg = Leg(0.0, 200.0, 1000.0, 200.0)
    plan = plan_turn(TurnStart(0.0, 0.0, math.pi / 2, 0.0), leg, MODEL, 1.0)
    assert plan.kind == "C" and plan.sweeps[0][0] == -1


def test_a_small_correction_is_never_a_loop():
    """A paddy lane's middle waypoint reached 3 m off the line, the nose 9 deg away from it
    and the reference turning back (seed 6061 run 9, lag 0.8 s): before the rule, the plain
    turn's 3.8 m overshoot made the planner fly a 336 deg loop and a 333 deg loop back. A
    two-turn plan turns at most half a turn more than the plain turn; here none lands, so
    the plain turn is taken and the straight phase takes out its overshoot."""
    model = TurnModel(MODEL.turn_rate_limit_radps, MODEL.turn_acceleration_limit_radps2, 0.1,
                      10.35, -0.064, -0.219, 0.8)
    leg = Leg(-20.0, 0.0, -20.0, -110.0)
    plan = plan_turn(TurnStart(-16.9, 19.66, -1.6027, -0.0926, -1.4145), leg, model, 1.0, 90.0)
    assert plan.kind == "C" and plan.sweeps[0][1] < math.radians(5.0)


def test_no_plan_when_already_on_course():
    leg = Leg(0.0, 0.0, 100.0, 0.0)
    assert plan_turn(TurnStart(-5.0, 0.5, math.radians(0.5), 0.0), leg, MODEL, 1.0) is None


def test_wind_is_in_the_prediction():
    model = TurnModel(*(getattr(MODEL, f) for f in ("turn_rate_limit_radps",
                      "turn_acceleration_limit_radps2", "dt_s", "airspeed_mps")),
                      wind_north_mps=1.0, wind_east_mps=0.0)
    north, east, heading, leg = CORNERS[0][1:]
    plan = plan_turn(TurnStart(north, east, heading, 0.0), leg, model, 1.0,
                     leg.length_m - 20.0)
    end = fly_plan(plan, north, east, heading, model)
    assert leg.cross_track_m(*end) == pytest.approx(plan.end_cross_track_m, abs=1e-6)
    assert abs(plan.end_cross_track_m) <= 1.0


@pytest.mark.parametrize("turn_deg", [45.0, -90.0, 135.0])
def test_a_plain_turn_from_its_lead_point_lands_on_the_line(turn_deg):
    """Flying north to a corner at the origin: started ``d`` before it, where the predicted
    margin is zero (bisection), the plain turn as executed ends on the next line. That lead
    is the arc's ``R tan(|dpsi| / 2)`` plus the roll-in, which :func:`lead_distance_m`
    estimates to within 3 m; from farther back the turn ends short, from nearer past."""
    course = math.radians(turn_deg)
    leg = Leg(0.0, 0.0, 400.0 * math.cos(course), 400.0 * math.sin(course))

    def margin(d):
        return single_turn(-d, 0.0, 0.0, 0.0, leg, MODEL)[1]

    low, high = 0.0, 400.0
    for _ in range(50):
        low, high = ((low + high) / 2, high) if margin((low + high) / 2) < 0 else (
            low, (low + high) / 2)
    lead = (low + high) / 2
    plan, _, along = single_turn(-lead, 0.0, 0.0, 0.0, leg, MODEL)
    assert plan.kind == "C" and plan.sweeps[0][0] == math.copysign(1, turn_deg)
    end = fly_plan(plan, -lead, 0.0, 0.0)
    assert leg.cross_track_m(*end) == pytest.approx(0.0, abs=1e-6)
    arc = 13.5 / MODEL.turn_rate_limit_radps * math.tan(abs(course) / 2)
    assert arc < lead < arc + 15.0 and along > arc
    assert lead_distance_m(course, MODEL) == pytest.approx(lead, abs=3.0)
    assert margin(lead + 5.0) > 0.0 > margin(lead - 5.0)


def test_no_single_turn_when_already_on_course():
    leg = Leg(0.0, 0.0, 100.0, 0.0)
    assert single_turn(-5.0, 0.5, math.radians(0.5), 0.0, leg, MODEL) is None


@pytest.mark.parametrize("delay_steps", [0, 3])
def test_the_path_offset_of_a_delayed_aircraft_is_its_delay(delay_steps):
    """An aircraft whose heading is, ``delay_steps`` periods late, that of an aircraft on the
    reference, through a 90 deg left turn from north in a 1 m/s wind: its path trails the
    reference's by ``V tau (u_start - u_end) = V tau (1, 1)``, ``V tau`` outside the new
    (westbound) line; on the reference (no delay), 0."""
    smoother = ReferenceSmoother(SETTINGS)
    smoother.reset(13.5, 100.0, 0.0)
    execution = TurnExecution(TurnPlan(((-1, math.pi / 2),), 0.0, 0.0), 0.0)
    on_reference = [0.0]  # its heading at each update: where the reference took it
    north, east = 50.0, -20.0
    offset = PathOffset(north, east, 0.0, 1.0)
    for k in range(200):  # the 6 s turn and 14 s after
        smoother.step(13.5, 100.0, -math.pi / 2, execution.to_go(smoother.heading_rad))
        offset.given(smoother.heading_rad, smoother.turn_rate_radps, 13.5, 0.1)
        on_reference.append(smoother.heading_rad + smoother.turn_rate_radps * 0.1)
        before, after = (on_reference[max(0, j - delay_steps)] for j in (k, k + 1))
        mid = 0.5 * (before + after)
        north += 13.5 * math.cos(mid) * 0.1
        east += (13.5 * math.sin(mid) + 1.0) * 0.1
    shift = 13.5 * 0.1 * delay_steps
    assert offset.offset_m(north, east) == pytest.approx((shift, shift), abs=0.05)
