"""Trim scheduled on the airspeed reference: the equilibrium the SMPC regulates about.

The paper's tracking formulation regulates ``dx = x - r`` with ``r`` an equilibrium of the
aircraft at the reference. A cruise speed 30 % off the design point moves the level-flight
equilibrium far from the nominal trim (at 0.7 x 13.5 m/s the trim angle of attack is
0.21 rad against 0.09 rad, throttle 0.19 against 0.45), so a reference built from the
nominal trim alone asks for a deviation the constraint box (alpha +-0.1 rad) cannot hold,
and the proportional policy ``u = u_trim + K dx + v`` settles with large offsets. Here the
longitudinal trim state and input are tabulated over airspeed (nominal mass and inertia:
those stay unknown to the controller) and interpolated linearly at ``u_ref``:

.. math::

    r = x_{trim}(u_{ref}) \\text{ with } u_{ref}, h_{ref} \\text{ in place of } u, h, \\qquad
    u = u_{trim}(u_{ref}) + K\\,\\delta x + v_0^* .

The QP's input rows are shifted by the same trim offset (``G_u`` of the loop design), so
its absolute input limits stay exact.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["TrimSchedule", "SCHEDULE_SPEED_SCALES", "trim_schedule_from_provider"]

#: Speed factors the schedule is tabulated at (the campaigns fly 0.7 ... 1.3).
SCHEDULE_SPEED_SCALES = tuple(np.round(np.linspace(0.65, 1.35, 15), 3))


@dataclass(frozen=True)
class TrimSchedule:
    """Longitudinal trim over airspeed.

    Attributes
    ----------
    airspeed_mps : ndarray (k,)
        Body-axis airspeed component u at each trim, increasing (the reference u_ref
        replaces u in the reference state, so it is looked up on the same axis).
    x_long : ndarray (k, 5)
        Trim states ``[u, alpha, theta, q, h]`` at each airspeed.
    u_long : ndarray (k, 2)
        Trim inputs ``[throttle, elevator]``.
    """

    airspeed_mps: np.ndarray
    x_long: np.ndarray
    u_long: np.ndarray

    def __post_init__(self) -> None:
        v = np.asarray(self.airspeed_mps, float)
        if v.ndim != 1 or len(v) < 2 or np.any(np.diff(v) <= 0):
            raise ValueError("trim schedule airspeeds must be increasing, at least two")
        if self.x_long.shape != (len(v), 5) or self.u_long.shape != (len(v), 2):
            raise ValueError("trim schedule tables do not match the airspeeds")

    @classmethod
    def from_rows(cls, rows) -> "TrimSchedule":
        """From ``(u, x_trim, u_trim)`` rows in any order (sorted here by the airspeed u)."""
        rows = sorted(rows, key=lambda r: r[0])
        return cls(airspeed_mps=np.array([float(r[0]) for r in rows]),
                   x_long=np.array([np.asarray(r[1], float) for r in rows]),
                   u_long=np.array([np.asarray(r[2], float) for r in rows]))

    def at(self, airspeed_mps: float) -> tuple[np.ndarray, np.ndarray]:
        """``(x_trim, u_trim)`` interpolated at ``airspeed_mps`` (held at the table ends)."""
        v = self.airspeed_mps
        k = min(max(int(np.searchsorted(v, airspeed_mps)) - 1, 0), len(v) - 2)
        w = min(max((airspeed_mps - float(v[k])) / float(v[k + 1] - v[k]), 0.0), 1.0)
        return ((1.0 - w) * self.x_long[k] + w * self.x_long[k + 1],
                (1.0 - w) * self.u_long[k] + w * self.u_long[k + 1])


def trim_schedule_from_provider(provider, dt_s: float,
                                speed_scales=SCHEDULE_SPEED_SCALES) -> TrimSchedule:
    """Tabulate the provider's nominal-mass trims over ``speed_scales``."""
    rows = []
    for s in speed_scales:
        models = provider(mass_scale=1.0, speed_scale=float(s), inertia_scale=1.0, dt_s=dt_s)
        lon = models.longitudinal
        # keyed on the body-axis u of the trim: the state u_ref stands in for
        rows.append((float(lon.x_trim[0]), np.asarray(lon.x_trim, float),
                     np.asarray(lon.u_trim, float)))
    return TrimSchedule.from_rows(rows)
