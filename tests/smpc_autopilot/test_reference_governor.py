import pytest

from smpc_autopilot.reference_governor import govern


def test_admissible_reference_is_taken_whole_with_one_solve():
    calls = []
    kappa, sol = govern(lambda k: calls.append(k) or ("ok", k))
    assert kappa == 1.0 and sol == ("ok", 1.0) and calls == [1.0]


@pytest.mark.parametrize("limit, expected", [(0.3, 0.25), (0.9, 0.875), (0.05, 0.0)])
def test_bisection_finds_the_largest_admissible_kappa(limit, expected):
    kappa, sol = govern(lambda k: k if k <= limit else None, bisections=3)
    assert kappa == expected and sol == expected


def test_nothing_admissible():
    assert govern(lambda k: None) == (0.0, None)
