"""Guidance settings: every parameter of the waypoint guidance and the heading loop.

One frozen record, units in the field names, ranges checked at construction; read from the
``[guidance]`` table of a TOML file by :func:`campaigns.config.load_settings` (an unknown key
is an error). The defaults are those of the MH850 at its cruise point:
13.5 m/s, 100 m above home, a 30 deg bank limit (minimum turn radius
``V**2 / (g tan 30 deg) = 32.2 m``) and the paper's 20 m proximity radius.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from aircraft.earth import GRAVITY_MPS2
from aircraft.model import NOMINAL_AIRSPEED_MPS

__all__ = ["GUIDANCE_PERIOD_S", "LEG_TOLERANCE_M", "GuidanceSettings", "SettingsError"]

#: Period of the guidance and the heading loop, s (the paper's 0.1 s).
GUIDANCE_PERIOD_S = 0.1
#: A leg may fall short of the proximity radius by this much (rounding through latitude
#: and longitude), m.
LEG_TOLERANCE_M = 1e-3


class SettingsError(ValueError):
    """A guidance setting is out of range, or a settings file is malformed."""


@dataclass(frozen=True)
class GuidanceSettings:
    """Parameters of the waypoint guidance, the reference smoother and the heading loop.

    Attributes
    ----------
    guidance_period_s : float
        Period of :meth:`WaypointGuidance.update` and of the heading loop, s.
    airspeed_mps : float
        Cruise airspeed reference ``u_ref``, m/s.
    altitude_m : float
        Altitude above home of the missions built by :mod:`guidance.patterns`, m.
    proximity_radius_m : float
        A waypoint is reached when the aircraft is inside this circle around it (the
        paper's proximity distance). It is also the shortest leg a mission may have: a
        shorter leg would put the next waypoint inside the circle of the previous one.
    max_acceptable_cte_m : float
        Half-width of the no-correction zone: on a leg, the cross-track correction acts only
        while ``|CTE|`` is larger than this.
    cte_gain_radpm : float
        Course correction per metre of cross-track error outside the no-correction zone
        (the slope of the intercept law at small errors), rad/m.
    max_intercept_deg : float
        Largest angle between the commanded course and the leg, deg; below 90 deg, so the
        aircraft always makes progress along the leg and cannot circle a waypoint.
    turn_rate_limit_dps : float
        Turn-rate limit of the heading reference, deg/s; must be reachable within the bank
        limit at the cruise airspeed (``g tan(bank) / V``).
    turn_exit_tolerance_deg : float
        A turn without a plan (less than 1 deg of heading to change at the waypoint) ends
        when the course is within this angle of the commanded course.
    lead_turns : bool
        Start the turn at a corner before its waypoint is reached, at the lead point from
        which one turn at the turn-rate limit ends on the next leg (about
        ``R tan(dpsi / 2)`` before the corner, ``R`` the turn radius): the corner is flown as
        an arc tangent to both legs, without overshoot. False turns only once the waypoint is
        reached, as the paper's sequence reads: a turn of 90 deg or more then overshoots the
        next leg and comes back to it (an "S").
    heading_lag_s : float
        Time constant with which the aircraft's heading follows the heading reference (the
        heading loop and the roll response together), s: the turn planner's model of the
        aircraft; 0 plans as if the aircraft flew the reference exactly. The default fits
        the JSBSim MH850 under the SMPC, whose paddy-field reversals (the bulbs) land 2.6 m
        off the next line on average with the kinematic aircraft's 0.45 s
        (:mod:`guidance.kinematic`, roll lag 0.3 s) and 1.6 m with 0.8 s.
    lead_delay_s : float
        How long the aircraft's path in a lead turn (``lead_turns``) trails the reference's,
        s, at the start of a flight: the turn starts this much earlier than one flown exactly
        on the reference would. A single turn from straight flight ends with the aircraft
        nearly caught up with the reference (the heading loop's feedforward and integral
        take out the lag of the roll-in), so the delay is small, unlike ``heading_lag_s``:
        0 fits the kinematic aircraft; the JSBSim MH850 under the SMPC, whose flight path
        also trails its nose in a banked turn, lands a 90 deg turn 2 to 3 m past the line
        with 0 (and a 135 deg one 3 to 4 m short: see ``lead_delay_gain``).
    lead_delay_gain : float
        Share of each lead turn's measured delay taken into the delay of its class (turns
        of about 45, 90 and 135 deg learn apart), 0 to 1: after every lead turn of 30 to
        150 deg (``sin|dpsi| > 0.5``) the guidance follows the aircraft's offset from the
        path planned for it, past the line; 5 s after the turn that offset (or, if the
        aircraft left the no-correction zone meanwhile, the farthest it got less half the
        zone) over ``V sin|dpsi|`` is that turn's delay. 0 keeps ``lead_delay_s``.
    airspeed_rate_limit_mps2 : float
        Rate limit of the airspeed reference, m/s^2.
    climb_rate_limit_mps : float
        Rate limit of the altitude reference, m/s.
    wind_correction : bool
        Convert the commanded course into a heading with a wind estimate (wind triangle),
        so the ground track, not the nose, follows the leg. Without it a crosswind leaves a
        steady cross-track error of ``w / (V cte_gain)`` outside the no-correction zone.
    wind_filter_time_constant_s : float
        Time constant of the first-order filter on the wind estimate, s. Faster filters
        take up a gust's crab sooner (2 s: about 10 % less heading wander on the urban and
        landslide straights than 5 s) but pass the turns' sideslip into the heading
        reference (paddy's short lanes: CTE RMS 1.71 m against 1.55 m; holding the estimate
        in turns did not recover it), so 5 s.
    heading_kp : float
        Proportional gain of the heading PID, rad of bank per rad of heading error.
    heading_ki_per_s : float
        Integral gain of the heading PID, rad of bank per rad s of heading error.
    heading_kd_s : float
        Derivative gain of the heading PID, rad of bank per rad/s of heading-error rate.
        A derivative turns the gusts' yaw jitter into bank commands: in the campaigns'
        Dryden turbulence 0.2 s flew about 10 % more heading change on the straights than
        0.1 s, 0.5 s about 60 % more, for the same CTE; 0 flew slightly less, but the
        kinematic aircraft (no damping of its own) then settles more slowly after the
        urban lead turns (CTE RMS 0.63 m against 0.44 m with late turns).
    heading_derivative_filter_s : float
        Time constant of the first-order filter on the derivative term, s.
    bank_limit_deg : float
        Limit on the bank-angle reference ``|phi_ref|``, deg.
    bank_rate_limit_dps : float
        Limit on the rate of change of ``phi_ref``, deg/s. It also bounds the turn
        acceleration of the heading reference, ``g / V`` times this rate.
    """

    guidance_period_s: float = GUIDANCE_PERIOD_S
    airspeed_mps: float = NOMINAL_AIRSPEED_MPS
    altitude_m: float = 100.0
    proximity_radius_m: float = 20.0
    max_acceptable_cte_m: float = 2.0
    cte_gain_radpm: float = 0.025
    max_intercept_deg: float = 45.0
    turn_rate_limit_dps: float = 20.0
    turn_exit_tolerance_deg: float = 10.0
    lead_turns: bool = True
    heading_lag_s: float = 0.8
    lead_delay_s: float = 0.0
    lead_delay_gain: float = 0.5
    airspeed_rate_limit_mps2: float = 0.5
    climb_rate_limit_mps: float = 2.0
    wind_correction: bool = True
    wind_filter_time_constant_s: float = 5.0
    heading_kp: float = 1.0
    heading_ki_per_s: float = 0.02
    heading_kd_s: float = 0.1
    heading_derivative_filter_s: float = 0.3
    bank_limit_deg: float = 30.0
    bank_rate_limit_dps: float = 15.0

    def __post_init__(self) -> None:
        for field in dataclasses.fields(self):
            value = getattr(self, field.name)
            if field.type == "bool":
                if not isinstance(value, bool):
                    raise SettingsError(f"{field.name}: expected true or false, got {value!r}")
                continue
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise SettingsError(f"{field.name}: expected a number, got {value!r}")
            if not math.isfinite(value):
                raise SettingsError(f"{field.name}: expected a finite number, got {value!r}")
        positive = ("guidance_period_s", "airspeed_mps", "proximity_radius_m", "cte_gain_radpm",
                    "turn_rate_limit_dps", "turn_exit_tolerance_deg", "airspeed_rate_limit_mps2",
                    "climb_rate_limit_mps", "wind_filter_time_constant_s", "heading_kp",
                    "heading_derivative_filter_s", "bank_rate_limit_dps")
        for name in positive:
            if getattr(self, name) <= 0:
                raise SettingsError(f"{name}: expected a value > 0, got {getattr(self, name)!r}")
        for name in ("max_acceptable_cte_m", "heading_ki_per_s", "heading_kd_s",
                     "heading_lag_s"):
            if getattr(self, name) < 0:
                raise SettingsError(f"{name}: expected a value >= 0, got {getattr(self, name)!r}")
        if not 0 <= self.lead_delay_gain <= 1:
            raise SettingsError(
                f"lead_delay_gain: expected 0 <= value <= 1, got {self.lead_delay_gain!r}")
        if not -2 <= self.lead_delay_s <= 2:
            raise SettingsError(
                f"lead_delay_s: expected -2 <= value <= 2, got {self.lead_delay_s!r}")
        if not 0 < self.max_intercept_deg < 90:
            raise SettingsError(
                f"max_intercept_deg: expected 0 < value < 90, got {self.max_intercept_deg!r}")
        if not 0 < self.bank_limit_deg < 90:
            raise SettingsError(
                f"bank_limit_deg: expected 0 < value < 90, got {self.bank_limit_deg!r}")
        if self.max_acceptable_cte_m >= self.proximity_radius_m:
            raise SettingsError(
                f"max_acceptable_cte_m: expected less than proximity_radius_m "
                f"({self.proximity_radius_m} m), got {self.max_acceptable_cte_m!r}")
        reachable = math.degrees(self.max_turn_rate_radps)
        if self.turn_rate_limit_dps > reachable:
            raise SettingsError(
                f"turn_rate_limit_dps: {self.turn_rate_limit_dps} deg/s needs more than the "
                f"{self.bank_limit_deg} deg bank limit allows at {self.airspeed_mps} m/s "
                f"(at most {reachable:.1f} deg/s)")

    @property
    def max_turn_rate_radps(self) -> float:
        """Turn rate at the bank limit and cruise airspeed, ``g tan(bank_limit) / V``, rad/s."""
        return GRAVITY_MPS2 * math.tan(math.radians(self.bank_limit_deg)) / self.airspeed_mps

    @property
    def turn_radius_m(self) -> float:
        """Radius of a turn at the turn-rate limit and cruise airspeed, ``V / omega``, m."""
        return self.airspeed_mps / math.radians(self.turn_rate_limit_dps)

    @property
    def min_turn_radius_m(self) -> float:
        """Radius of a turn at the bank limit and cruise airspeed, ``V**2 / (g tan phi)``, m."""
        return self.airspeed_mps / self.max_turn_rate_radps
