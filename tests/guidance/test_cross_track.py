"""Signed cross-track error against closed-form cases, every leg direction."""

import math

import pytest

from guidance.cross_track import Leg, cross_track_error


def paper_cte(north, east, start, end):
    """The paper's formula (undefined on east-west legs), unsigned."""
    m = (end[1] - start[1]) / (end[0] - start[0])
    return abs(east - m * north - (start[1] - m * start[0])) / math.sqrt(m * m + 1)


@pytest.mark.parametrize("start, end, point, expected", [
    # due north: east of the leg is right, positive
    ((0, 0), (100, 0), (50, 3), 3.0),
    ((0, 0), (100, 0), (50, -3), -3.0),
    # due east: south of the leg is right
    ((0, 0), (0, 100), (-4, 50), 4.0),
    ((0, 0), (0, 100), (4, 50), -4.0),
    # due south and due west
    ((100, 0), (0, 0), (50, -2), 2.0),
    ((0, 100), (0, 0), (5, 50), 5.0),
    # the four quadrants: north-east, south-east, south-west, north-west legs
    ((0, 0), (100, 100), (0, 10), 10 / math.sqrt(2)),
    ((0, 0), (-100, 100), (0, 10), -10 / math.sqrt(2)),
    ((0, 0), (-100, -100), (0, 10), -10 / math.sqrt(2)),
    ((0, 0), (100, -100), (0, 10), 10 / math.sqrt(2)),
    # a 3-4-5 leg away from the origin
    ((10, 20), (10 + 40, 20 + 30), (10 - 3, 20 + 4), 5.0),
])
def test_closed_form(start, end, point, expected):
    assert cross_track_error(point[0], point[1], start, end) == pytest.approx(expected, abs=1e-12)


@pytest.mark.parametrize("angle_deg", [0, 30, 60, 89, 91, 120, 179, 181, 240, 300, 359])
def test_equals_the_papers_formula_where_it_is_defined(angle_deg):
    a = math.radians(angle_deg)
    start, end = (12.0, -7.0), (12.0 + 300 * math.cos(a), -7.0 + 300 * math.sin(a))
    for point in [(40.0, 25.0), (-100.0, 3.0), (200.0, -150.0)]:
        ours = cross_track_error(*point, start, end)
        assert abs(ours) == pytest.approx(paper_cte(*point, start, end), rel=1e-9, abs=1e-9)


def test_on_the_line_and_along_track():
    leg = Leg(0.0, 0.0, 0.0, 200.0)
    assert leg.cross_track_m(0.0, 120.0) == 0.0
    assert leg.along_track_m(7.0, 120.0) == pytest.approx(120.0)
    assert leg.along_track_m(0.0, -30.0) == pytest.approx(-30.0)
    assert leg.length_m == pytest.approx(200.0)
    assert leg.course_rad == pytest.approx(math.pi / 2)


def test_a_leg_needs_two_points():
    with pytest.raises(ValueError):
        Leg(1.0, 2.0, 1.0, 2.0)
