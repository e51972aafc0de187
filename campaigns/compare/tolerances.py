"""Tolerances of the trajectory comparison (``python -m campaigns.compare``).

One frozen record, units in the field names, every value a non-negative number (``inf``
reports a metric without gating it), loaded from a TOML file with one ``[tolerances]`` table
by :func:`load_tolerances` (the project's one reader, :mod:`campaigns.config`); an unknown
or ill-typed key is an error. The defaults are written out in
``campaigns/compare/tolerances.toml`` (a test checks that the file and this class agree).

A pair of runs passes a metric when ``|new - ref| <= tolerance`` (deviations: when the
deviation is at most the tolerance).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path

from campaigns.config import SettingsError, load_settings

__all__ = ["DEFAULT_TOLERANCES_PATH", "Tolerances", "load_tolerances"]

#: The default tolerances file, shipped with the package.
DEFAULT_TOLERANCES_PATH = Path(__file__).resolve().parent / "tolerances.toml"


@dataclass(frozen=True)
class Tolerances:
    """Largest accepted difference between a reference run and a new run, per metric.

    Attributes
    ----------
    horizontal_path_max_m, horizontal_path_rms_m : float
        Horizontal distance between the two tracks aligned by progress along the planned
        path (each point to the nearest point of the other track at about the same
        progress), maximum and RMS over the samples, m.
    vertical_path_max_m : float
        Altitude difference at those matched points, maximum, m.
    horizontal_time_max_m, horizontal_time_rms_m : float
        Horizontal distance between the two positions at the same time, maximum and RMS
        over the common time span, m. Loose by default: a timing shift of ``dt`` along a
        track flown at ``V`` is a distance ``V dt`` here and nothing under path alignment.
    vertical_time_max_m : float
        Altitude difference at the same time, maximum, m.
    progress_m : float
        Difference of the progress along the planned path reached at the end of the run, m.
    cte_rms_m, cte_max_m : float
        Differences of the straight-leg cross-track error RMS and maximum, m.
    violation_fraction : float
        Largest difference, over the Table III states, of the share of samples outside the
        bound (a fraction in [0, 1]: 0.01 is one percentage point).
    battery_used_pct : float
        Difference of the state-of-charge drop, percentage points.
    mission_time_s : float
        Difference of the simulated time flown, s.
    waypoints_reached : float
        Difference of the number of waypoints reached (0: any difference fails).
    """

    horizontal_path_max_m: float = 3.0
    horizontal_path_rms_m: float = 1.0
    vertical_path_max_m: float = 1.0
    horizontal_time_max_m: float = 30.0
    horizontal_time_rms_m: float = 15.0
    vertical_time_max_m: float = 2.0
    progress_m: float = 30.0
    cte_rms_m: float = 0.5
    cte_max_m: float = 2.0
    violation_fraction: float = 0.01
    battery_used_pct: float = 0.25
    mission_time_s: float = 2.0
    waypoints_reached: float = 0.0

    def __post_init__(self) -> None:
        for field in dataclasses.fields(self):
            value = getattr(self, field.name)
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise SettingsError(f"{field.name}: expected a number, got {value!r}")
            if math.isnan(value) or value < 0:
                raise SettingsError(
                    f"{field.name}: expected a number >= 0 (inf: not gated), got {value!r}")

    @classmethod
    def default(cls) -> Tolerances:
        """The tolerances of ``campaigns/compare/tolerances.toml``."""
        return load_tolerances(DEFAULT_TOLERANCES_PATH)


def load_tolerances(path: str | Path) -> Tolerances:
    """The ``[tolerances]`` table of the file at ``path`` (nothing else in it); keys left out
    keep their default.

    Raises
    ------
    campaigns.config.SettingsError
        One line naming the file and the key (unknown key, wrong type, negative value).
    """
    return load_settings(path, Tolerances, "tolerances", only_table=True)
