"""Run records (``OUT/runs/run_NNN.json``) and the campaign summary (``OUT/summary.json``).

A run's record holds its drawn parameters, its status (``completed`` or ``failed`` with a
``reason``), its wall time, the metrics of its log and the facts of its flight, among them
``loop_steps``: every autopilot step of each loop counted by what served it
(:mod:`campaigns.sil.loop_steps`),
``{"longitudinal": {"hard": N, "soft": N, "feedback": N}, "lateral": {...}}``. A failed run
has the counts of the steps it flew before it failed (all zero when no autopilot flew);
``null`` when they are not known (its worker died, or the record predates the count). The
summary is derived from the run records on disk only, so it can be rebuilt at any time
(``summarize(out_dir)``): nothing in it lives only in the memory of the process that ran the
campaign.
"""

from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from campaigns.sil.flight_log import atomic_write_text
from campaigns.sil import loop_steps
from campaigns.metrics import DEVIATION_BOUNDS, REFERENCE_BOUNDS, RunMetrics
from campaigns.montecarlo import RunSpec
from campaigns.settings import CampaignSettings

__all__ = ["RunRecord", "run_paths", "read_record", "summarize", "write_summary",
           "completed_indices"]

COMPLETED = "completed"
FAILED = "failed"


def _clean(value):
    """JSON has no NaN: write it as null."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_clean(v) for v in value]
    return value


@dataclass(frozen=True)
class RunRecord:
    """The result of one run.

    Attributes
    ----------
    spec : RunSpec
        The run's drawn parameters.
    status : str
        ``completed`` or ``failed``.
    reason : str
        Why a run failed (exception type and message); empty when completed.
    wall_time_s : float
        Wall-clock time of the flight in its worker, s.
    metrics : RunMetrics or None
        Metrics of the log (of the part flown, for a failed run); None if nothing was flown.
    extra : dict
        Facts of the flight written at the record's top level (``loop_steps``, trim, time
        cap; see :class:`campaigns.sil.loop.Flight`).
    """

    spec: RunSpec
    status: str
    reason: str = ""
    wall_time_s: float = float("nan")
    metrics: RunMetrics | None = None
    extra: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        """Flat JSON-able dict: spec, status, timing, then the metrics."""
        out = dataclasses.asdict(self.spec)
        out.update(status=self.status, reason=self.reason, wall_time_s=self.wall_time_s)
        if self.metrics is not None:
            out.update(self.metrics.to_dict())
            sim = self.metrics.sim_time_s
            out["real_time_factor"] = (sim / self.wall_time_s
                                       if self.wall_time_s > 0 else float("nan"))
            out["wall_per_sim"] = self.wall_time_s / sim if sim > 0 else float("nan")
            out["compute_per_sim_s"] = (self.metrics.compute_s / sim
                                        if sim > 0 else float("nan"))
        out.update(self.extra)
        return _clean(out)

    def write(self, path: str | Path) -> None:
        atomic_write_text(path, json.dumps(self.to_dict(), indent=1) + "\n")


def run_paths(out_dir: str | Path, index: int) -> tuple[Path, Path]:
    """``(csv, json)`` paths of run ``index`` in a campaign folder."""
    runs = Path(out_dir) / "runs"
    return runs / f"run_{index:03d}.csv", runs / f"run_{index:03d}.json"


def read_record(path: str | Path) -> dict | None:
    """A run record as a dict, or None if the file is missing or unreadable."""
    try:
        return json.loads(Path(path).read_text())
    except (OSError, json.JSONDecodeError):
        return None


def completed_indices(out_dir: str | Path, runs: int) -> set[int]:
    """Runs whose record says completed and whose log file exists (resume skips them)."""
    done = set()
    for index in range(runs):
        csv_path, json_path = run_paths(out_dir, index)
        record = read_record(json_path)
        if record and record.get("status") == COMPLETED and csv_path.is_file():
            done.add(index)
    return done


_STATS_FIELDS = ("sim_time_s", "wall_time_s", "real_time_factor", "compute_per_sim_s",
                 "battery_used_pct", "battery_left_pct", "cte_rms_m", "cte_max_m",
                 "qp_median_ms", "qp_p99_ms", "fallbacks", "waypoints_reached",
                 "altitude_error_rms_m", "step_median_ms", "step_p99_ms",
                 "extra_heading_turns", "straight_heading_wander_turns",
                 "extra_heading_turns_in_turns", "straight_track_hold_wander_turns")


def _stats(values: list) -> dict:
    arr = np.array([v for v in values if v is not None], dtype=float)
    if arr.size == 0:
        return {"mean": None, "median": None, "min": None, "max": None}
    return {"mean": float(np.mean(arr)), "median": float(np.median(arr)),
            "min": float(np.min(arr)), "max": float(np.max(arr))}


def summarize(out_dir: str | Path, settings: CampaignSettings) -> dict:
    """The campaign summary, derived from the run records in ``out_dir/runs``.

    ``aggregate`` summarizes the completed runs: count of completed and failed runs, and
    mean / median / min / max of each scalar metric; ``violation_fraction`` pools the samples of all
    completed runs (share of all their samples outside each bound), and
    ``violation_fraction_max`` is the worst run's share. ``loop_steps`` pools the loop steps
    by kind of the completed runs that have counts, and ``loop_step_shares`` gives each
    kind's fraction of all steps of its loop (``{"longitudinal": {"hard": 0.97, "soft": 0.0,
    "feedback": 0.03}, "lateral": {...}}``; null for a loop without steps).

    Every run in ``runs`` has a ``loop_steps`` entry (null when its record has none).
    """
    runs = []
    for index in range(settings.runs):
        record = read_record(run_paths(out_dir, index)[1])
        if record is None:
            record = {"index": index, "status": "missing", "reason": "no run record"}
        record.setdefault("loop_steps", None)
        runs.append(record)
    completed = [r for r in runs if r.get("status") == COMPLETED]
    aggregate: dict = {
        "runs": len(runs),
        "completed": len(completed),
        "failed": sum(r.get("status") == FAILED for r in runs),
        "missions_completed": sum(bool(r.get("mission_completed")) for r in completed),
    }
    for name in _STATS_FIELDS:
        aggregate[name] = _stats([r.get(name) for r in completed])
    pooled, worst = {}, {}
    samples = np.array([r.get("samples", 0) for r in completed], dtype=float)
    for name in DEVIATION_BOUNDS:
        shares = np.array([r["violation_fraction"][name] for r in completed], dtype=float)
        pooled[name] = (float(np.sum(shares * samples) / np.sum(samples))
                        if samples.sum() > 0 else None)
        worst[name] = float(np.max(shares)) if shares.size else None
    aggregate["violation_fraction"] = pooled
    aggregate["violation_fraction_max"] = worst
    aggregate["violation_max"] = {
        name: (float(max(r["violation_max"][name] for r in completed)) if completed else None)
        for name in DEVIATION_BOUNDS
    }
    # against the guidance's own references (u, h, phi), pooled and worst run
    refs = [r for r in completed if r.get("reference_violation_fraction")]
    w = np.array([r.get("samples", 0) for r in refs], dtype=float)
    aggregate["reference_violation_fraction"] = {
        name: (float(np.sum([r["reference_violation_fraction"][name] for r in refs] * w)
                     / np.sum(w)) if w.sum() > 0 else None) for name in REFERENCE_BOUNDS}
    aggregate["reference_violation_fraction_max"] = {
        name: (float(max(r["reference_violation_fraction"][name] for r in refs))
               if refs else None) for name in REFERENCE_BOUNDS}
    gov = [r for r in completed if r.get("governed_share")]
    wg = np.array([r.get("samples", 0) for r in gov], dtype=float)
    aggregate["governed_share"] = {
        loop: (float(np.sum([r["governed_share"][loop] for r in gov] * wg) / np.sum(wg))
               if wg.sum() > 0 else None) for loop in ("longitudinal", "lateral")}
    steps = loop_steps.pooled([r["loop_steps"] for r in completed])
    aggregate["loop_steps"] = steps
    aggregate["loop_step_shares"] = loop_steps.shares(steps)
    return _clean({"scenario": settings.scenario, "controller": settings.controller,
                   "controller_dt_s": settings.controller_dt_s, "seed": settings.seed,
                   "mission_path": settings.mission_path, "runs": runs,
                   "aggregate": aggregate})


def write_summary(out_dir: str | Path, settings: CampaignSettings) -> dict:
    """Derive the summary from the run files and write ``summary.json`` atomically."""
    summary = summarize(out_dir, settings)
    atomic_write_text(Path(out_dir) / "summary.json", json.dumps(summary, indent=1) + "\n")
    return summary
