"""Angle wrapping: the one helper every guidance module uses for angle differences."""

from __future__ import annotations

import math

__all__ = ["wrap_pi"]

_TWO_PI = 2.0 * math.pi


def wrap_pi(angle_rad: float) -> float:
    """Wrap an angle to the half-open interval ``[-pi, pi)``.

    ``wrap_pi(a - b)`` is the signed shortest rotation from ``b`` to ``a``; ``+pi`` maps to
    ``-pi``, so the result is unique.

    Parameters
    ----------
    angle_rad : float
        Any finite angle, rad.

    Returns
    -------
    float
        The same direction in ``[-pi, pi)``, rad.
    """
    wrapped = (angle_rad + math.pi) % _TWO_PI - math.pi
    # float modulo can round a tiny negative input up to 2 pi, which lands on +pi
    return wrapped - _TWO_PI if wrapped >= math.pi else wrapped
