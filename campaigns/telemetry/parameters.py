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
=================  =======================  =====  ==============  =========================

A value inside its range may still be refused when it does not fit the others or the
mission (the guidance settings' own checks: a turn rate the bank limit cannot reach at the
airspeed, a no-correction zone as wide as the proximity radius, a proximity radius longer
than a leg, a loiter circle tighter than the turn rate allows); the refusal names the
parameters involved.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["PARAMETERS", "ParameterSpec", "ParameterTable", "LOITER_RADIUS"]

#: The pseudo-field of the loiter radius (a setting of the flight modes, not the guidance).
LOITER_RADIUS = "loiter_radius_m"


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
)

_BY_NAME = {spec.name: spec for spec in PARAMETERS}
_BY_SETTING = {spec.setting: spec for spec in PARAMETERS}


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
        """The values of ``settings`` (a GuidanceSettings) and the loiter radius."""
        return cls({spec.name: (loiter_radius_m if spec.setting == LOITER_RADIUS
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
        if not spec.low <= value <= spec.high:
            return (f"{name} {value:g} {spec.unit} outside [{spec.low:g}, {spec.high:g}] "
                    f"{spec.unit}")
        return ""

    def settings_changes(self, overrides: dict[str, float] | None = None) -> dict[str, float]:
        """The GuidanceSettings fields the values give (with ``overrides`` by name)."""
        values = dict(self.values, **(overrides or {}))
        return {spec.setting: values[spec.name] for spec in PARAMETERS
                if spec.setting != LOITER_RADIUS}

    def loiter_radius_m(self, overrides: dict[str, float] | None = None) -> float:
        """The loiter radius the values give (with ``overrides`` by name), m."""
        values = dict(self.values, **(overrides or {}))
        return values[_BY_SETTING[LOITER_RADIUS].name]

    @staticmethod
    def explain(reason: str) -> str:
        """``reason`` with setting names replaced by the parameters that stand for them."""
        for spec in PARAMETERS:
            reason = reason.replace(spec.setting, spec.name)
        return reason
