"""A loop design's uncertain linear model as the checks fly it: the interpolant A(q), B(q) of
its grid models (:func:`model_at`), and the flight log's names of its state deviations
(:func:`deviation_names`).
"""

from __future__ import annotations

import numpy as np

from ..uncertainty import hat_weights

__all__ = ["grid_points_per_axis", "model_at", "deviation_names"]


def grid_points_per_axis(loop) -> int:
    """Grid points per uncertainty axis of a loop design (G = g**3 grid models)."""
    return int(round(loop.A_grid.shape[0] ** (1.0 / 3.0)))


def model_at(loop, s: np.ndarray, g: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    r"""A(q), B(q) of a loop design at the normalized parameter ``s`` in [-1, 1]^3:

    .. math:: A(s) = \sum_g \lambda_g(s) A_g, \qquad B(s) = \sum_g \lambda_g(s) B_g,

    lambda the trilinear hat weights (:func:`~smpc_autopilot.uncertainty.hat_weights`) on the
    design's grid models, as the offline sampling draws them."""
    lam = hat_weights(np.asarray(s, float)[None, :], g or grid_points_per_axis(loop))[0]
    G, n, m = loop.B_grid.shape
    return ((lam @ loop.A_grid.reshape(G, -1)).reshape(n, n),
            (lam @ loop.B_grid.reshape(G, -1)).reshape(n, m))


#: Suffix of a state's deviation name by its SI unit (the flight log's ``d*`` columns).
_UNIT_SUFFIX = {"m/s": "mps", "rad": "rad", "rad/s": "radps", "m": "m"}


def deviation_names(loop) -> tuple[str, ...]:
    """The flight log's name of each state deviation of a loop, ``d<state>_<unit>``
    (``du_mps``, ``dq_radps``, ``dphi_rad``; units of :mod:`aircraft.linear_models`); a
    state of unknown unit is ``d<state>``."""
    from aircraft.linear_models import (LATERAL_STATE_UNITS, LATERAL_STATES,
                                        LONGITUDINAL_STATE_UNITS, LONGITUDINAL_STATES)

    units = dict(zip(LONGITUDINAL_STATES + LATERAL_STATES,
                     LONGITUDINAL_STATE_UNITS + LATERAL_STATE_UNITS))
    return tuple(f"d{s}_{_UNIT_SUFFIX[units[s]]}" if units.get(s) in _UNIT_SUFFIX else f"d{s}"
                 for s in loop.states)
