"""Heading loop: a PID from the heading reference ``psi_ref`` to the bank reference ``phi_ref``.

As in the paper, a PID on the heading error gives the roll-angle reference that the
autopilot (SMPC or LQMPC) tracks:

    e = wrap(psi_ref - psi)                        (the one wrap of the loop)
    phi_ref = phi_ff + Kp e + Ki integral(e) + Kd de_f/dt,
    phi_ff = atan(V r_ref / g)                    (coordinated-turn feedforward),

``de_f/dt`` the derivative of ``e`` through a first-order filter, then limited to
``|phi_ref| <= bank_limit`` and ``|d phi_ref / dt| <= bank_rate_limit``. The integrator
stops while the output is saturated in the direction of the error (conditional
integration, no wind-up in long turns). ``r_ref`` is the smoother's turn rate, so in a turn
at the reference's rate the PID only trims the residual error.
"""

from __future__ import annotations

import math

from aircraft.earth import GRAVITY_MPS2
from guidance.angles import wrap_pi
from guidance.settings import GuidanceSettings

__all__ = ["HeadingLoop"]


class HeadingLoop:
    """PID heading-to-bank loop with bank and bank-rate limits.

    Parameters
    ----------
    settings : GuidanceSettings
        Gains (``heading_kp``, ``heading_ki_per_s``, ``heading_kd_s``), derivative filter,
        limits and the period ``guidance_period_s`` at which :meth:`update` is called.
    feedforward : bool, optional
        Add the coordinated-turn bank ``atan(V r_ref / g)``; default True.
    """

    __slots__ = ("_dt", "_kp", "_ki", "_kd", "_beta", "_bank_max", "_step_max", "_v",
                 "_feedforward", "_integral", "_derivative", "_last_error", "phi_ref_rad")

    def __init__(self, settings: GuidanceSettings, *, feedforward: bool = True) -> None:
        self.retune(settings)
        self._feedforward = feedforward
        self.reset()

    def retune(self, settings: GuidanceSettings) -> None:
        """Take the gains and limits of ``settings`` from the next :meth:`update` on,
        keeping the integrator, the derivative and the bank reference (a parameter changed
        in flight). The period ``guidance_period_s`` must not change."""
        self._dt = settings.guidance_period_s
        self._kp, self._ki, self._kd = (settings.heading_kp, settings.heading_ki_per_s,
                                        settings.heading_kd_s)
        self._beta = self._dt / (settings.heading_derivative_filter_s + self._dt)
        self._bank_max = math.radians(settings.bank_limit_deg)
        self._step_max = math.radians(settings.bank_rate_limit_dps) * self._dt
        self._v = settings.airspeed_mps

    def reset(self, bank_rad: float = 0.0) -> None:
        """Clear the integrator and derivative; the bank reference starts at ``bank_rad``."""
        self._integral = 0.0
        self._derivative = 0.0
        self._last_error: float | None = None
        self.phi_ref_rad = float(bank_rad)

    def update(self, psi_ref_rad: float, psi_rad: float, turn_rate_ref_radps: float = 0.0,
               airspeed_mps: float | None = None) -> float:
        """One period of the loop.

        Parameters
        ----------
        psi_ref_rad, psi_rad : float
            Heading reference and measured heading, rad (any range).
        turn_rate_ref_radps : float, optional
            Turn rate of the heading reference, rad/s, for the feedforward.
        airspeed_mps : float, optional
            Airspeed for the feedforward, m/s; the cruise airspeed when omitted.

        Returns
        -------
        float
            ``phi_ref``, rad, positive right wing down (a right turn).
        """
        dt = self._dt
        error = wrap_pi(psi_ref_rad - psi_rad)
        if self._last_error is not None:
            # difference of two wrapped errors, itself wrapped: no jump when e crosses pi
            rate = wrap_pi(error - self._last_error) / dt
            self._derivative += self._beta * (rate - self._derivative)
        self._last_error = error
        command = self._kp * error + self._kd * self._derivative
        if self._feedforward and turn_rate_ref_radps:
            speed = airspeed_mps if airspeed_mps else self._v
            command += math.atan(speed * turn_rate_ref_radps / GRAVITY_MPS2)
        integral = self._integral + error * dt
        unclipped = command + self._ki * integral
        bank_max = self._bank_max
        if -bank_max < unclipped < bank_max or (unclipped > 0) != (error > 0):
            self._integral = integral
        command += self._ki * self._integral
        command = max(-bank_max, min(bank_max, command))
        step = command - self.phi_ref_rad
        step_max = self._step_max
        if step > step_max:
            step = step_max
        elif step < -step_max:
            step = -step_max
        self.phi_ref_rad += step
        return self.phi_ref_rad
