"""Metrics of one run, computed from its 10 Hz flight log.

* Cross-track error: RMS and maximum of ``|cte_m|`` over the samples where the guidance is
  on a straight leg (the paper applies and evaluates the CTE on straights, turns excluded),
  ``cte_rms_m = sqrt(mean(cte^2))``.
* Violation fraction of each constrained state: the share of samples with
  ``|dx_j| > b_j``, ``b`` the state-deviation box of the paper's Table III (bounds on the
  deviation from the reference state, the quantity the SMPC's chance constraints bound).
* Battery used: ``soc(0) - soc(end)``, percentage points of the stated total energy.
* QP effort: median and 99th percentile of the logged solve times of the QPs, in ms;
  fallbacks: number of autopilot steps that used the fallback law.
* Waypoints reached: the guidance's count of waypoints reached (proximity circle entered
  or finish line crossed), last row of the log.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from campaigns.flight_log import FlightLog

__all__ = ["DEVIATION_BOUNDS", "STRAIGHT_PHASE", "RunMetrics", "compute_metrics"]

#: Table III: bound on |state - reference| for each deviation column of the log, SI.
DEVIATION_BOUNDS: dict[str, float] = {
    "du_mps": 2.0, "dalpha_rad": 0.1, "dtheta_rad": 0.1, "dq_radps": 0.1, "dh_m": 2.0,
    "dv_mps": 2.0, "dp_radps": 0.1, "dr_radps": 0.1, "dphi_rad": 0.1,
}

#: Code of the straight-leg phase in the log's ``phase`` column (``guidance.waypoints.Phase``).
STRAIGHT_PHASE = 2


@dataclass(frozen=True)
class RunMetrics:
    """Metrics of one run (JSON-able).

    Attributes
    ----------
    sim_time_s : float
        Simulated time flown.
    samples : int
        Rows of the 10 Hz log.
    cte_rms_m, cte_max_m : float
        CTE RMS and maximum on straight legs, m (NaN when no straight sample).
    violation_fraction : dict
        Per deviation column, the share of samples outside Table III's bound, in [0, 1].
    violation_max : dict
        Per deviation column, ``max |dx_j|`` in the column's unit.
    battery_used_pct : float
        State-of-charge drop over the run, percentage points.
    battery_left_pct : float
        State of charge at the end, %.
    qp_median_ms, qp_p99_ms : float
        Median and 99th percentile of the logged QP solve times, ms.
    compute_s : float
        Autopilot wall time over the run (all QPs, measured around each step), s.
    fallbacks : int
        Autopilot steps that used the fallback.
    waypoints_reached : int
        Waypoints passed (see the module docstring).
    mission_completed : bool
        The guidance reported the mission done.
    """

    sim_time_s: float
    samples: int
    cte_rms_m: float
    cte_max_m: float
    violation_fraction: dict
    violation_max: dict
    battery_used_pct: float
    battery_left_pct: float
    qp_median_ms: float
    qp_p99_ms: float
    compute_s: float
    fallbacks: int
    waypoints_reached: int
    mission_completed: bool

    def to_dict(self) -> dict:
        return asdict(self)


def _finite_or_nan(values: np.ndarray, fn) -> float:
    values = values[np.isfinite(values)]
    return float(fn(values)) if values.size else float("nan")


def compute_metrics(log: FlightLog) -> RunMetrics:
    """Metrics of a flight log (see the module docstring for each definition)."""
    if len(log) == 0:
        raise ValueError("empty flight log")
    straight = log["phase"] == STRAIGHT_PHASE
    cte = np.abs(log["cte_m"][straight])
    fractions, maxima = {}, {}
    for name, bound in DEVIATION_BOUNDS.items():
        dev = np.abs(log[name])
        fractions[name] = float(np.mean(dev > bound))
        maxima[name] = float(np.max(dev))
    solves = np.concatenate([log["qp_long_solve_s"], log["qp_lat_solve_s"]])
    solves = solves[np.isfinite(solves) & (solves > 0)] * 1e3
    done = bool(log["mission_done"][-1] > 0)
    reached = int(log["waypoints_reached"][-1])
    return RunMetrics(
        sim_time_s=float(log["time_s"][-1]),
        samples=len(log),
        cte_rms_m=_finite_or_nan(cte, lambda x: np.sqrt(np.mean(x**2))),
        cte_max_m=_finite_or_nan(cte, np.max),
        violation_fraction=fractions,
        violation_max=maxima,
        battery_used_pct=float(log["battery_soc_pct"][0] - log["battery_soc_pct"][-1]),
        battery_left_pct=float(log["battery_soc_pct"][-1]),
        qp_median_ms=float(np.median(solves)) if solves.size else float("nan"),
        qp_p99_ms=float(np.percentile(solves, 99)) if solves.size else float("nan"),
        compute_s=float(np.sum(log["compute_s"])),
        fallbacks=int(np.sum(log["fallbacks"])),
        waypoints_reached=reached,
        mission_completed=done,
    )
