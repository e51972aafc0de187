import math

import pytest

from guidance.angles import wrap_pi


@pytest.mark.parametrize("angle, expected", [
    (0.0, 0.0), (math.pi, -math.pi), (-math.pi, -math.pi), (3 * math.pi, -math.pi),
    (math.radians(190), math.radians(-170)), (math.radians(-190), math.radians(170)),
    (-1e-17, -1e-17), (2 * math.pi - 1e-17, 0.0), (1000.0, math.remainder(1000.0, 2 * math.pi)),
])
def test_wrap(angle, expected):
    wrapped = wrap_pi(angle)
    assert -math.pi <= wrapped < math.pi
    assert wrapped == pytest.approx(expected, abs=1e-12)


def test_shortest_rotation_across_the_seam():
    assert wrap_pi(math.radians(-179) - math.radians(179)) == pytest.approx(math.radians(2))
