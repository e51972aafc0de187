"""The comparison of two campaigns' flights, run pair by run pair, within tolerances.

Runs are paired by index and seed; for each pair:

* horizontal and vertical deviation between the two tracks, aligned by time and aligned by
  progress along the planned path (:mod:`campaigns.compare.align`: a run that flies the same
  path a little later deviates under the first, not under the second);
* difference in final progress along the planned path;
* differences in straight-leg CTE RMS and maximum, in the share of samples outside Table
  III's box (worst state), in battery used, in simulated time, in waypoints reached; and
  the two runs' status (a run that completed in REF and failed in NEW fails the pair).

The wall-clock columns of the logs (:data:`campaigns.sil.flight_log.TIMING_COLUMNS`) and the
timing metrics of the records are never compared: they differ between identical runs.
Tolerances: :class:`campaigns.compare.tolerances.Tolerances` (defaults in
``campaigns/compare/tolerances.toml``). The command line is :mod:`campaigns.compare.cli`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from campaigns.compare.align import (Track, TrackDeviation, path_aligned_deviation,
                                     path_progress, resample_polyline,
                                     time_aligned_deviation)
from campaigns.compare.inputs import (CampaignData, RunData,
                                      check_same_scenario, load_input, pair_runs,
                                      planned_path_of)
from campaigns.compare.tolerances import Tolerances
from campaigns.metrics import DEVIATION_BOUNDS

__all__ = ["MetricResult", "PairComparison", "Comparison", "compare_pair", "compare_inputs",
           "compare_paths", "format_table", "differing_rows", "TRACK_SPACING_M"]


#: Spacing of the stand-in planned path taken from REF's track when no mission file is
#: known (two bare CSVs), m.
TRACK_SPACING_M = 20.0


@dataclass(frozen=True)
class MetricResult:
    """One compared quantity of one pair of runs.

    Attributes
    ----------
    name : str
        The metric (a key of :class:`Tolerances`, or ``status``).
    ref, new : float or str or None
        The two values (None for deviations, which are between the runs).
    difference : float
        ``|new - ref|``, or the deviation itself; NaN when it cannot be computed.
    tolerance : float or None
        The tolerance (None for ``status``, which must be equal).
    unit : str
        Unit of the values.
    detail : str
        Where it comes from (e.g. the worst state of a violation share).
    """

    name: str
    ref: object
    new: object
    difference: float
    tolerance: float | None
    unit: str = ""
    detail: str = ""

    @property
    def passed(self) -> bool:
        if self.tolerance is None:
            return self.ref == self.new
        if math.isnan(self.difference):
            # both sides undefined (e.g. no straight-leg sample in either run) is agreement
            return _is_missing(self.ref) and _is_missing(self.new) and self.ref is not None
        return self.difference <= self.tolerance


def _is_missing(value) -> bool:
    return value is None or (isinstance(value, float) and math.isnan(value))


@dataclass(frozen=True)
class PairComparison:
    """Comparison of one pair of runs (same index and seed)."""

    index: int
    seed: int | None
    ref: RunData
    new: RunData
    time_deviation: TrackDeviation
    path_deviation: TrackDeviation
    metrics: tuple[MetricResult, ...]
    ref_progress_m: np.ndarray = field(repr=False)
    new_progress_m: np.ndarray = field(repr=False)

    @property
    def passed(self) -> bool:
        return all(m.passed for m in self.metrics)

    @property
    def failures(self) -> tuple[MetricResult, ...]:
        return tuple(m for m in self.metrics if not m.passed)


@dataclass(frozen=True)
class Comparison:
    """Comparison of two inputs: every pair, the tolerances used, notes."""

    ref: CampaignData
    new: CampaignData
    tolerances: Tolerances
    pairs: tuple[PairComparison, ...]
    planned_path: tuple[np.ndarray, np.ndarray] = field(repr=False)
    path_source: str = ""
    notes: tuple[str, ...] = ()

    @property
    def passed(self) -> bool:
        return all(p.passed for p in self.pairs)

    @property
    def exit_code(self) -> int:
        return 0 if self.passed else 1


def _number(value) -> float:
    if value is None or isinstance(value, bool):
        return float("nan") if value is None else float(value)
    try:
        return float(value)
    except (TypeError, ValueError):
        return float("nan")


def _scalar(name: str, ref: dict, new: dict, tol: float, unit: str, key: str | None = None
            ) -> MetricResult:
    a, b = _number(ref.get(key or name)), _number(new.get(key or name))
    return MetricResult(name, a, b, abs(b - a), tol, unit)


def _violation(ref: dict, new: dict, tol: float) -> MetricResult:
    """Largest difference of the violation shares over the Table III states."""
    va, vb = ref.get("violation_fraction") or {}, new.get("violation_fraction") or {}
    worst, name_worst, a_worst, b_worst = -1.0, "", float("nan"), float("nan")
    for name in DEVIATION_BOUNDS:
        a, b = _number(va.get(name)), _number(vb.get(name))
        d = abs(b - a)
        if math.isnan(d):
            if not (math.isnan(a) and math.isnan(b)):
                return MetricResult("violation_fraction", a, b, float("nan"), tol, "",
                                    name)
            continue
        if d > worst:
            worst, name_worst, a_worst, b_worst = d, name, a, b
    if worst < 0:
        return MetricResult("violation_fraction", float("nan"), float("nan"), float("nan"),
                            tol, "")
    return MetricResult("violation_fraction", a_worst, b_worst, worst, tol, "", name_worst)


def _track(log, path_north, path_east) -> Track:
    """The log's track with its progress along the planned path."""
    return Track.from_log(log, path_progress(log["north_m"], log["east_m"], path_north,
                                             path_east))


def compare_pair(ref: RunData, new: RunData, tol: Tolerances, path_north, path_east
                 ) -> PairComparison:
    """Compare one pair of runs along the planned path ``(path_north, path_east)``."""
    a, b = _track(ref.log, path_north, path_east), _track(new.log, path_north, path_east)
    rs, ns = a.progress_m, b.progress_m
    by_time = time_aligned_deviation(a.time_s, a.north_m, a.east_m, a.h_m,
                                     b.time_s, b.north_m, b.east_m, b.h_m)
    by_path = path_aligned_deviation(a, b)
    r, n = ref.record, new.record
    end_r = float(rs[-1]) if rs.size else float("nan")
    end_n = float(ns[-1]) if ns.size else float("nan")
    metrics = (
        MetricResult("status", ref.status, new.status, float("nan"), None,
                     detail=(new.record.get("reason") or ref.record.get("reason") or "")
                     if ref.status != new.status else ""),
        MetricResult("horizontal_path_max_m", None, None, by_path.horizontal_max_m,
                     tol.horizontal_path_max_m, "m",
                     f"at t = {by_path.worst_time_s:.1f} s" if by_path.matched else
                     "no samples matched"),
        MetricResult("horizontal_path_rms_m", None, None, by_path.horizontal_rms_m,
                     tol.horizontal_path_rms_m, "m"),
        MetricResult("vertical_path_max_m", None, None, by_path.vertical_max_m,
                     tol.vertical_path_max_m, "m"),
        MetricResult("horizontal_time_max_m", None, None, by_time.horizontal_max_m,
                     tol.horizontal_time_max_m, "m",
                     f"at t = {by_time.worst_time_s:.1f} s" if by_time.matched else
                     "no common time"),
        MetricResult("horizontal_time_rms_m", None, None, by_time.horizontal_rms_m,
                     tol.horizontal_time_rms_m, "m"),
        MetricResult("vertical_time_max_m", None, None, by_time.vertical_max_m,
                     tol.vertical_time_max_m, "m"),
        MetricResult("progress_m", end_r, end_n, abs(end_n - end_r), tol.progress_m, "m"),
        _scalar("cte_rms_m", r, n, tol.cte_rms_m, "m"),
        _scalar("cte_max_m", r, n, tol.cte_max_m, "m"),
        _violation(r, n, tol.violation_fraction),
        _scalar("battery_used_pct", r, n, tol.battery_used_pct, "pp"),
        _scalar("mission_time_s", r, n, tol.mission_time_s, "s", key="sim_time_s"),
        _scalar("waypoints_reached", r, n, tol.waypoints_reached, ""),
    )
    return PairComparison(ref.index, ref.seed if ref.seed is not None else new.seed, ref, new,
                          by_time, by_path, metrics, rs, ns)


def compare_inputs(ref: CampaignData, new: CampaignData, tol: Tolerances) -> Comparison:
    """Pair the runs, check the scenario, compare every pair.

    Raises
    ------
    CompareInputError
        The runs cannot be paired or the scenarios differ.
    """
    notes = list(check_same_scenario(ref, new))
    pairs = pair_runs(ref, new)
    planned = planned_path_of(ref, new)
    if planned is not None:
        north, east, source = np.asarray(planned[0]), np.asarray(planned[1]), planned[2]
    else:  # two bare CSVs: measure progress along REF's first track instead
        first = pairs[0][0].log
        if len(first) == 0:
            first = pairs[0][1].log
        north, east = resample_polyline(first["north_m"], first["east_m"], TRACK_SPACING_M)
        source = f"REF track {pairs[0][0].csv_path.name} (no mission file)"
        notes.append(f"no mission file: progress measured along {source}")
    results = tuple(compare_pair(a, b, tol, north, east) for a, b in pairs)
    return Comparison(ref, new, tol, results, (north, east), source, tuple(notes))


def compare_paths(ref_path: str | Path, new_path: str | Path,
                  tolerances: Tolerances | None = None) -> Comparison:
    """Load both inputs and compare them (the CLI without printing)."""
    tol = tolerances if tolerances is not None else Tolerances.default()
    ref = load_input(ref_path, "REF")
    new = load_input(new_path, "NEW")
    return compare_inputs(ref, new, tol)


# ---------------------------------------------------------------------------- table

def _fmt(value, unit: str = "") -> str:
    if value is None:
        return "-"
    if isinstance(value, str):
        return value
    if isinstance(value, float) and math.isnan(value):
        return "nan"
    if isinstance(value, float) and math.isinf(value):
        return "inf"
    if unit == "" and float(value).is_integer() and abs(value) < 1e9:
        return f"{int(value)}"
    return f"{value:.4g}" if abs(value) < 1e-3 and value != 0 else f"{value:.3f}"


def table_rows(comparison: Comparison) -> list[list[str]]:
    """The table as rows of text cells (header first)."""
    rows = [["run", "seed", "metric", "ref", "new", "diff/dev", "tol", "result", "detail"]]
    for pair in comparison.pairs:
        for m in pair.metrics:
            rows.append([str(pair.index), str(pair.seed) if pair.seed is not None else "-",
                         m.name, _fmt(m.ref, m.unit), _fmt(m.new, m.unit),
                         _fmt(m.difference, m.unit) if m.tolerance is not None else "",
                         _fmt(m.tolerance, m.unit) if m.tolerance is not None else "equal",
                         "ok" if m.passed else "FAIL", m.detail])
    return rows


def format_table(comparison: Comparison) -> str:
    """Fixed-width table, one row per (run, metric), and the verdict lines."""
    rows = table_rows(comparison)
    widths = [max(len(r[j]) for r in rows) for j in range(len(rows[0]))]
    right = {3, 4, 5, 6}
    lines = [f"REF {comparison.ref.describe()}", f"NEW {comparison.new.describe()}",
             f"planned path: {comparison.path_source}"]
    lines += [f"note: {note}" for note in comparison.notes]
    for i, row in enumerate(rows):
        cells = [c.rjust(w) if j in right else c.ljust(w)
                 for j, (c, w) in enumerate(zip(row, widths))]
        lines.append("  ".join(cells).rstrip())
        if i == 0:
            lines.append("  ".join("-" * w for w in widths))
    for pair in comparison.pairs:
        if not pair.passed:
            lines += differing_rows(pair)
    lines.append(verdict(comparison))
    return "\n".join(lines)


#: Columns shown in the rows printed for a failing pair (those both logs have).
ROW_COLUMNS = ("time_s", "north_m", "east_m", "h_m", "cte_m", "waypoints_reached")


def differing_rows(pair: PairComparison) -> list[str]:
    """The REF and NEW log rows compared where the pair deviates most, under each
    alignment (by time: the rows at that time; by path: a sample and the sample of the
    other track nearest its match), as text lines."""
    names = [c for c in ROW_COLUMNS if c in pair.ref.log.columns and c in pair.new.log.columns]
    lines = []
    for label, dev in (("path", pair.path_deviation), ("time", pair.time_deviation)):
        if not dev.matched or dev.worst_ref_row < 0 or dev.worst_new_row < 0:
            continue
        lines.append(f"run {pair.index}: rows at the largest deviation aligned by {label} "
                     f"({dev.horizontal_max_m:.3f} m):")
        lines.append("      " + "  ".join(f"{c:>17}" for c in names))
        for side, log, row in (("REF", pair.ref.log, dev.worst_ref_row),
                               ("NEW", pair.new.log, dev.worst_new_row)):
            lines.append(f"  {side} " + "  ".join(f"{log[c][row]:17.10g}" for c in names))
    return lines


def verdict(comparison: Comparison) -> str:
    """One line: pass, or the failing runs and metrics."""
    n = len(comparison.pairs)
    failing = [p for p in comparison.pairs if not p.passed]
    if not failing:
        return f"PASS: {n} of {n} run pairs within tolerance"
    parts = []
    for pair in failing:
        items = [f"status {m.ref} -> {m.new}" for m in pair.failures if m.tolerance is None]
        items += [f"{m.name} {_fmt(m.difference, m.unit)} > {_fmt(m.tolerance, m.unit)}"
                  for m in pair.failures
                  if m.tolerance is not None and not math.isnan(m.difference)]
        undefined = [m.name for m in pair.failures
                     if m.tolerance is not None and math.isnan(m.difference)]
        if len(undefined) > 2:  # e.g. a run that failed before its first log row
            items.append(f"{len(undefined)} metrics n/a (no samples to compare)")
        else:
            items += [f"{name} n/a" for name in undefined]
        parts.append(f"run {pair.index}: {', '.join(items)}")
    return f"FAIL: {len(failing)} of {n} run pairs out of tolerance; " + "; ".join(parts)
