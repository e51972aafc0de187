"""Trajectory smoother: a kinematically feasible reference for airspeed, altitude and heading.

The waypoint logic asks for a heading, an airspeed and an altitude that can jump (a new leg
starts, a waypoint at another altitude becomes active). The smoother turns those demands
into references a fixed-wing aircraft can fly at cruise speed ``V``:

* heading: a second-order tracker with the turn rate ``|r| <= r_max`` (the turn-rate limit)
  and the turn acceleration ``|dr/dt| <= a_max = (g / V) * p_max``, ``p_max`` the bank-rate
  limit: a coordinated turn needs ``phi = atan(V r / g)``, so bounding ``dr/dt`` bounds the
  bank rate the reference asks for. It brakes on the curve ``r = sqrt(a_max |e|)`` (a
  deceleration of ``a_max / 2``, so the limit never binds while braking) and, within
  ``a_max T**2`` of the target, follows ``r = e / T`` with ``T = 0.5 s``, so it settles
  without overshoot or chatter;
* airspeed and altitude: rate limits of ``airspeed_rate_limit_mps2`` and
  ``climb_rate_limit_mps``.

The heading tracker is :func:`track_heading`, a pure function: the turn planner
(:mod:`guidance.turns`) runs the same one forward to predict where a turn ends. The turn
rate of the reference, ``turn_rate_radps``, is passed on to the heading loop as a bank
feedforward.
"""

from __future__ import annotations

import math

from aircraft.earth import GRAVITY_MPS2
from guidance.angles import wrap_pi
from guidance.settings import GuidanceSettings

__all__ = ["ReferenceSmoother", "track_heading"]

#: Time constant of the linear zone at the end of a heading change, s.
SETTLE_TIME_S = 0.5


def track_heading(heading_rad: float, rate_radps: float, to_go_rad: float, r_max: float,
                  a_max: float, dt: float) -> tuple[float, float]:
    """One step of the heading tracker.

    Parameters
    ----------
    heading_rad, rate_radps : float
        Reference heading (rad) and turn rate (rad/s) now.
    to_go_rad : float
        Signed angle still to turn, rad (``wrap(target - heading)`` for the short way
        round; any value to force a direction or a turn of more than half a circle).
    r_max, a_max, dt : float
        Turn-rate limit (rad/s), turn-acceleration limit (rad/s^2), step (s).

    Returns
    -------
    tuple of float
        Heading (not wrapped) and turn rate after the step.
    """
    magnitude = abs(to_go_rad)
    wanted = min(r_max, math.sqrt(a_max * magnitude), magnitude / SETTLE_TIME_S)
    change = math.copysign(wanted, to_go_rad) - rate_radps
    limit = a_max * dt
    if change > limit:
        change = limit
    elif change < -limit:
        change = -limit
    rate_radps += change
    return heading_rad + rate_radps * dt, rate_radps


class ReferenceSmoother:
    """Rate- and acceleration-limited references; call :meth:`reset`, then :meth:`step`.

    Attributes
    ----------
    airspeed_mps, altitude_m, heading_rad, turn_rate_radps : float
        The current references; ``heading_rad`` is in ``[-pi, pi)``.
    """

    __slots__ = ("dt_s", "turn_rate_limit_radps", "turn_acceleration_limit_radps2", "_du",
                 "_dh", "airspeed_mps", "altitude_m", "heading_rad", "turn_rate_radps")

    def __init__(self, settings: GuidanceSettings) -> None:
        self.retune(settings)
        self.reset(settings.airspeed_mps, 0.0, 0.0)

    def retune(self, settings: GuidanceSettings) -> None:
        """Take the limits of ``settings`` from the next :meth:`step` on, keeping the
        references where they are (a parameter changed in flight)."""
        self.dt_s = settings.guidance_period_s
        self.turn_rate_limit_radps = math.radians(settings.turn_rate_limit_dps)
        #: ``a_max = (g / V) * bank_rate_limit``, rad/s^2
        self.turn_acceleration_limit_radps2 = (GRAVITY_MPS2 / settings.airspeed_mps
                                               * math.radians(settings.bank_rate_limit_dps))
        self._du = settings.airspeed_rate_limit_mps2 * self.dt_s
        self._dh = settings.climb_rate_limit_mps * self.dt_s

    def reset(self, airspeed_mps: float, altitude_m: float, heading_rad: float,
              turn_rate_radps: float = 0.0) -> None:
        """Start the references at the given values (e.g. the aircraft's current state)."""
        self.airspeed_mps = float(airspeed_mps)
        self.altitude_m = float(altitude_m)
        self.heading_rad = wrap_pi(heading_rad)
        self.turn_rate_radps = float(turn_rate_radps)

    def step(self, airspeed_mps: float, altitude_m: float, heading_rad: float,
             heading_to_go_rad: float | None = None) -> None:
        """Advance the references one guidance period toward the demanded values.

        The heading turns the short way to ``heading_rad``, unless ``heading_to_go_rad``
        (a signed angle) says how far and which way to turn.
        """
        du = airspeed_mps - self.airspeed_mps
        self.airspeed_mps += du if -self._du <= du <= self._du else math.copysign(self._du, du)
        dh = altitude_m - self.altitude_m
        self.altitude_m += dh if -self._dh <= dh <= self._dh else math.copysign(self._dh, dh)
        to_go = (wrap_pi(heading_rad - self.heading_rad) if heading_to_go_rad is None
                 else heading_to_go_rad)
        heading, self.turn_rate_radps = track_heading(
            self.heading_rad, self.turn_rate_radps, to_go, self.turn_rate_limit_radps,
            self.turn_acceleration_limit_radps2, self.dt_s)
        self.heading_rad = wrap_pi(heading)
