"""The vehicle's parameters as a ground station sees them: names, units, ranges, values.

Each parameter stands for one setting of the guidance (a field of
:class:`guidance.settings.GuidanceSettings`) or of the flight modes (the loiter radius),
in the setting's own unit. The list is fixed: the same names at the same indices, in this
order, for the life of the vehicle (the parameter protocol identifies a parameter by its
index as well as its name, and ``param_count`` never changes).

=================  =======================  =====  ==============  =========================
name               setting                  unit   range           what it does
=================  =======================  =====  ==============  =========================
``WP_RADIUS``      proximity_radius_m       m      5 .. 100        a waypoint is reached inside it
``WP_LOITER_RAD``  loiter radius            m      30 .. 1000      circles of RTL, LOITER, GUIDED
``AIRSPD_CRUISE``  airspeed_mps             m/s    9 .. 18         airspeed reference
``NAV_MAX_CTE``    max_acceptable_cte_m     m      0 .. 50         no-correction zone half-width
``NAV_TURN_RATE``  turn_rate_limit_dps      deg/s  2 .. 40         heading reference turn rate
``ROLL_LIMIT_DEG`` bank_limit_deg           deg    10 .. 45        bank reference limit
``NAV_ROLL_RATE``  bank_rate_limit_dps      deg/s  2 .. 60         bank reference rate limit
``FS_GCS_TIMEOUT`` failsafe                 s      0 .. 120        no GCS heartbeat for it: act (0: off)
``FS_GCS_ACTION``  failsafe                 -      0 .. 2          0 continue, 1 RTL, 2 LOITER
``BATT_LOW_PCT``   failsafe                 %      0 .. 100        charge at or below: RTL (0: off)
``BATT_CRT_PCT``   failsafe                 %      0 .. 100        charge at or below: loiter home
=================  =======================  =====  ==============  =========================

The failsafes' parameters are the vehicle's (:mod:`campaigns.telemetry.failsafes`), not the
guidance's: their defaults are :data:`FAILSAFE_DEFAULTS`.

A value inside its range may still be refused when it does not fit the others or the
mission (the guidance settings' own checks: a turn rate the bank limit cannot reach at the
airspeed, a no-correction zone as wide as the proximity radius, a proximity radius longer
than a leg, a loiter circle tighter than the turn rate allows); the refusal names the
parameters involved.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["PARAMETERS", "ParameterSpec", "ParameterTable", "LOITER_RADIUS",
           "FAILSAFE_DEFAULTS"]

#: The pseudo-field of the loiter radius (a setting of the flight modes, not the guidance).
LOITER_RADIUS = "loiter_radius_m"
#: The failsafes' parameters and their defaults: ArduPlane's FS_GCS_TIMEOUT 5 s, RTL on a
#: lost link (FS_GCS_ENABL / FS_LONG_ACTN), the low and critical battery at 20 % and 10 %.
FAILSAFE_DEFAULTS = {"FS_GCS_TIMEOUT": 5.0, "FS_GCS_ACTION": 1.0, "BATT_LOW_PCT": 20.0,
                     "BATT_CRT_PCT": 10.0}
#: The pseudo-field of the vehicle's failsafe parameters.
FAILSAFE = "failsafe"


@dataclass(frozen=True)
class ParameterSpec:
    """One parameter: its MAVLink name (at most 16 characters), the setting it stands for,
    its unit and its range (inclusive)."""

    name: str
    setting: str
    unit: str
    low: float
    high: float
    description: str


#: Every parameter, in index order.
PARAMETERS: tuple[ParameterSpec, ...] = (
    ParameterSpec("WP_RADIUS", "proximity_radius_m", "m", 5.0, 100.0,
                  "waypoint proximity (acceptance) radius"),
    ParameterSpec("WP_LOITER_RAD", LOITER_RADIUS, "m", 30.0, 1000.0,
                  "radius of the RTL, LOITER and GUIDED circles"),
    ParameterSpec("AIRSPD_CRUISE", "airspeed_mps", "m/s", 9.0, 18.0, "cruise airspeed"),
    ParameterSpec("NAV_MAX_CTE", "max_acceptable_cte_m", "m", 0.0, 50.0,
                  "half-width of the no-correction zone on legs"),
    ParameterSpec("NAV_TURN_RATE", "turn_rate_limit_dps", "deg/s", 2.0, 40.0,
                  "turn-rate limit of the heading reference"),
    ParameterSpec("ROLL_LIMIT_DEG", "bank_limit_deg", "deg", 10.0, 45.0,
                  "bank-angle reference limit"),
    ParameterSpec("NAV_ROLL_RATE", "bank_rate_limit_dps", "deg/s", 2.0, 60.0,
                  "bank-angle reference rate limit"),
    ParameterSpec("FS_GCS_TIMEOUT", FAILSAFE, "s", 0.0, 120.0,
                  "no ground-station heartbeat for this long: FS_GCS_ACTION (0: off)"),
    ParameterSpec("FS_GCS_ACTION", FAILSAFE, "-", 0.0, 2.0,
                  "on a lost ground station: 0 continue, 1 RTL, 2 LOITER"),
    ParameterSpec("BATT_LOW_PCT", FAILSAFE, "%", 0.0, 100.0,
                  "charge at or below it: RTL (0: off)"),
    ParameterSpec("BATT_CRT_PCT", FAILSAFE, "%", 0.0, 100.0,
                  "charge at or below it: loiter at home (0: off)"),
)

_BY_NAME = {spec.name: spec for spec in PARAMETERS}
_BY_SETTING = {spec.setting: spec for spec in PARAMETERS if spec.setting != FAILSAFE}


class ParameterTable:
    """The parameters' values (see the module docstring).

    Parameters
    ----------
    values : dict of str to float
        A value for every parameter of :data:`PARAMETERS`.

    Attributes
    ----------
    read_only_reason : str
        When not empty the table refuses every change and says why (a campaign's flights
        are fixed by its settings).
    """

    def __init__(self, values: dict[str, float]) -> None:
        missing = [spec.name for spec in PARAMETERS if spec.name not in values]
        unknown = [name for name in values if name not in _BY_NAME]
        if missing or unknown:
            raise ValueError(f"parameters: missing {missing}, unknown {unknown}")
        self.values = {spec.name: float(values[spec.name]) for spec in PARAMETERS}
        self.read_only_reason = ""

    @classmethod
    def from_settings(cls, settings, loiter_radius_m: float) -> ParameterTable:
        """The values of ``settings`` (a GuidanceSettings), the loiter radius and the
        failsafes' defaults."""
        return cls({spec.name: (loiter_radius_m if spec.setting == LOITER_RADIUS
                                else FAILSAFE_DEFAULTS[spec.name] if spec.setting == FAILSAFE
                                else getattr(settings, spec.setting)) for spec in PARAMETERS})

    @property
    def names(self) -> list[str]:
        """The names in index order."""
        return [spec.name for spec in PARAMETERS]

    def __len__(self) -> int:
        return len(PARAMETERS)

    def index(self, name: str) -> int:
        """Index of ``name`` (KeyError if unknown)."""
        return self.names.index(_BY_NAME[name].name)

    def spec(self, name: str) -> ParameterSpec:
        """The spec of ``name`` (KeyError if unknown)."""
        return _BY_NAME[name]

    def check_range(self, name: str, value: float) -> str:
        """Why ``value`` cannot be ``name``'s, or '' when it is finite and in range."""
        spec = _BY_NAME[name]
        if not math.isfinite(value):
            return f"{name} {value!r}: not a finite number"
        if spec.unit == "-" and value != round(value):
            return f"{name} {value:g}: expected a whole number"
        if not spec.low <= value <= spec.high:
            return (f"{name} {value:g} {spec.unit} outside [{spec.low:g}, {spec.high:g}] "
                    f"{spec.unit}")
        return ""

    def settings_changes(self, overrides: dict[str, float] | None = None) -> dict[str, float]:
        """The GuidanceSettings fields the values give (with ``overrides`` by name)."""
        values = dict(self.values, **(overrides or {}))
        return {spec.setting: values[spec.name] for spec in PARAMETERS
                if spec.setting not in (LOITER_RADIUS, FAILSAFE)}

    def loiter_radius_m(self, overrides: dict[str, float] | None = None) -> float:
        """The loiter radius the values give (with ``overrides`` by name), m."""
        values = dict(self.values, **(overrides or {}))
        return values[_BY_SETTING[LOITER_RADIUS].name]

    @staticmethod
    def explain(reason: str) -> str:
        """``reason`` with setting names replaced by the parameters that stand for them."""
        for spec in PARAMETERS:
            if spec.setting != FAILSAFE:
                reason = reason.replace(spec.setting, spec.name)
        return reason
