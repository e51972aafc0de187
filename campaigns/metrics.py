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
* Altitude error RMS: ``sqrt(mean((h - h_ref)^2))`` over the whole flight, m.
* Reference violation fraction: the share of samples with ``|u - u_ref| > 2 m/s``,
  ``|h - h_ref| > 2 m`` and ``|phi - phi_ref| > 0.1 rad`` against the guidance's and the
  heading loop's own references (the ``d*`` columns are deviations from the autopilot's
  reference trajectory, which approaches these references with the aircraft's dynamics).
* Autopilot step time: median and 99th percentile of the wall time of one autopilot step
  (both loops, everything the step does: observer, target, QPs, governor), ms.
* Governed share: per loop, the share of log rows whose step's governor kappa was below 1.
* Extra heading turns: heading change flown beyond the mission's planned turns, in full
  turns: ``(sum |diff(psi_1s)| - planned) / (2 pi)`` with ``psi_1s`` the unwrapped heading
  averaged over 1 s and ``planned`` the mission's turning at the run's turn radius
  (:func:`planned_turn_rad`: the absolute bearing changes at its interior waypoints, a
  reversal across a lane narrower than two turn radii as the bulb it needs; NaN when not
  given). The 1 s average takes out the turbulence's fast heading jitter, not the slow
  wander of a long mission in gusts. It is split in two:
  ``straight_heading_wander_turns``, the part of ``sum |diff(psi_1s)|`` between 1 s windows
  flown wholly on straight legs (there the planned heading is constant, so all of it is
  wander: gusts and cross-track corrections, growing with the time on straights), and
  ``extra_heading_turns_in_turns``, the rest beyond the plan (the turns' overshoot,
  loops and the approach). Beside them, ``straight_track_hold_wander_turns``: the wander
  the same straight windows would show on an aircraft that held its ground track exactly
  in the run's Dryden gusts (:func:`aircraft.wind.track_hold_heading_wander_radps` times
  their duration; NaN when not given): the crab the gusts ask for, a yardstick for the
  flown wander.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from aircraft.linear_models import (LATERAL_STATES, LONGITUDINAL_STATES, TABLE_III_LAT,
                                    TABLE_III_LONG)
from campaigns.sil.flight_log import COLUMNS, FlightLog

__all__ = ["DEVIATION_BOUNDS", "REFERENCE_BOUNDS", "STRAIGHT_PHASE", "RunMetrics",
           "compute_metrics", "planned_turn_rad", "extra_heading_turns",
           "straight_heading_wander_turns", "straight_track_hold_wander_turns",
           "heading_means_1s", "straight_window_pairs"]

def _deviation_column(state: str) -> str:
    """The log's deviation column of a state: ``d`` + its state column (``du_mps``)."""
    (column,) = [c for c in COLUMNS if c.rsplit("_", 1)[0] == state and not c.startswith("d")]
    return "d" + column


_TABLE_III = dict(zip(LONGITUDINAL_STATES + LATERAL_STATES, TABLE_III_LONG + TABLE_III_LAT))

#: Table III: bound on |state - reference| for each deviation column of the log, SI
#: (``du_mps``: 2.0, ..., ``dphi_rad``: 0.1).
DEVIATION_BOUNDS: dict[str, float] = {_deviation_column(s): b for s, b in _TABLE_III.items()}

#: Bounds on the state against the guidance's references: (state column, reference, bound),
#: Table III's for u, h and phi.
REFERENCE_BOUNDS: dict[str, tuple[str, str, float]] = {
    s: (_deviation_column(s)[1:], ref, _TABLE_III[s])
    for s, ref in (("u", "u_ref_mps"), ("h", "h_ref_m"), ("phi", "phi_ref_rad"))}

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
    altitude_error_rms_m : float
    reference_violation_fraction : dict
        ``{"u", "h", "phi"}`` shares outside the bounds against the guidance's references.
    step_median_ms, step_p99_ms : float
        Autopilot step wall time (both loops), ms.
    governed_share : dict
        ``{"longitudinal", "lateral"}``: share of rows with kappa < 1.
    extra_heading_turns : float
        Heading change beyond the planned turns, full turns (module docstring).
    straight_heading_wander_turns, extra_heading_turns_in_turns : float
        Its two parts: on straight legs, and the rest (module docstring).
    straight_track_hold_wander_turns : float
        A track-holding aircraft's wander on the same straight windows (module docstring).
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
    altitude_error_rms_m: float = float("nan")
    reference_violation_fraction: dict | None = None
    step_median_ms: float = float("nan")
    step_p99_ms: float = float("nan")
    governed_share: dict | None = None
    extra_heading_turns: float = float("nan")
    straight_heading_wander_turns: float = float("nan")
    extra_heading_turns_in_turns: float = float("nan")
    straight_track_hold_wander_turns: float = float("nan")

    def to_dict(self) -> dict:
        return asdict(self)


def _finite_or_nan(values: np.ndarray, fn) -> float:
    values = values[np.isfinite(values)]
    return float(fn(values)) if values.size else float("nan")


def planned_turn_rad(north_m, east_m, turn_radius_m: float = 0.0) -> float:
    """The heading change a polyline asks of an aircraft that turns with radius R, rad: the
    sum of the absolute bearing changes at its interior waypoints, except that a reversal
    (two turns the same way adding up to 180 deg) across a leg of length d < 2 R counts the
    least such an aircraft can turn there, the bulb of ``pi + 2 acos(d / (2 R))`` (330 deg
    for the paddy field's 20 m lanes at R = 38.7 m), not the two corners' 180 deg.
    ``turn_radius_m = 0`` (a point that turns on the spot): the plain sum."""
    n, e = np.asarray(north_m, float), np.asarray(east_m, float)
    legs = np.hypot(np.diff(n), np.diff(e))
    bearing = np.arctan2(np.diff(e), np.diff(n))
    turns = (np.diff(bearing) + np.pi) % (2.0 * np.pi) - np.pi  # turns[i] ends legs[i]
    total = float(np.sum(np.abs(turns)))
    for i in range(len(turns) - 1):
        d = legs[i + 1]  # the leg between turn i and turn i + 1
        if (d < 2.0 * turn_radius_m and turns[i] * turns[i + 1] > 0
                and abs(abs(turns[i] + turns[i + 1]) - np.pi) < np.radians(1.0)):
            total += (np.pi + 2.0 * np.arccos(d / (2.0 * turn_radius_m))
                      - abs(turns[i]) - abs(turns[i + 1]))
    return total


def heading_means_1s(psi_rad: np.ndarray, samples_per_s: int) -> np.ndarray:
    """The unwrapped heading averaged over consecutive 1 s windows (whole windows only)."""
    psi = np.unwrap(np.asarray(psi_rad, float))
    k = len(psi) // samples_per_s
    return psi[:k * samples_per_s].reshape(k, samples_per_s).mean(axis=1)


def extra_heading_turns(psi_rad: np.ndarray, planned_rad: float, samples_per_s: int = 10
                        ) -> float:
    """Heading change flown beyond ``planned_rad``, in full turns (module docstring)."""
    mean_1s = heading_means_1s(psi_rad, samples_per_s)
    if len(mean_1s) < 2 or not np.isfinite(planned_rad):
        return float("nan")
    return float((np.sum(np.abs(np.diff(mean_1s))) - planned_rad) / (2.0 * np.pi))


def straight_window_pairs(phase: np.ndarray, windows: int, samples_per_s: int) -> np.ndarray:
    """For each pair of consecutive 1 s windows, whether both are wholly on a straight leg."""
    on_straight = np.all(np.asarray(phase)[:windows * samples_per_s].reshape(
        windows, samples_per_s) == STRAIGHT_PHASE, axis=1)
    return on_straight[1:] & on_straight[:-1]


def straight_heading_wander_turns(psi_rad: np.ndarray, phase: np.ndarray,
                                  samples_per_s: int = 10) -> float:
    """``sum |diff(psi_1s)|`` between consecutive 1 s windows whose samples are all on a
    straight leg, in full turns (module docstring); NaN for less than 2 s of log."""
    mean_1s = heading_means_1s(psi_rad, samples_per_s)
    k = len(mean_1s)
    if k < 2:
        return float("nan")
    both = straight_window_pairs(phase, k, samples_per_s)
    return float(np.sum(np.abs(np.diff(mean_1s))[both]) / (2.0 * np.pi))


def straight_track_hold_wander_turns(phase: np.ndarray, wander_radps: float,
                                     samples_per_s: int = 10) -> float:
    """``wander_radps`` (a track-holding aircraft's mean heading change per second,
    :func:`aircraft.wind.track_hold_heading_wander_radps`) over the pairs of straight 1 s
    windows :func:`straight_heading_wander_turns` sums, in full turns."""
    k = len(phase) // samples_per_s
    if k < 2 or not np.isfinite(wander_radps):
        return float("nan")
    pairs = int(np.sum(straight_window_pairs(phase, k, samples_per_s)))
    return float(wander_radps * pairs / (2.0 * np.pi))


def compute_metrics(log: FlightLog, planned_turn: float = float("nan"),
                    track_hold_wander_radps: float = float("nan")) -> RunMetrics:
    """Metrics of a flight log (see the module docstring for each definition);
    ``planned_turn`` is the mission's :func:`planned_turn_rad`, ``track_hold_wander_radps``
    the run's :func:`aircraft.wind.track_hold_heading_wander_radps`."""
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
    columns = set(log.columns)
    ref_fraction = {name: float(np.mean(np.abs(log[col] - log[ref]) > bound))
                    for name, (col, ref, bound) in REFERENCE_BOUNDS.items()}
    per_step = np.array([])
    if "qp_solves" in columns:
        n_solves = log["qp_solves"]
        ok = n_solves > 0
        per_step = log["compute_s"][ok] / n_solves[ok] * 1e3
    governed = None
    if {"loop_long_kappa", "loop_lat_kappa"} <= columns:
        governed = {"longitudinal": float(np.mean(log["loop_long_kappa"] < 1.0)),
                    "lateral": float(np.mean(log["loop_lat_kappa"] < 1.0))}
    extra = extra_heading_turns(log["psi_rad"], planned_turn)
    wander = straight_heading_wander_turns(log["psi_rad"], log["phase"])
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
        altitude_error_rms_m=float(np.sqrt(np.mean((log["h_m"] - log["h_ref_m"]) ** 2))),
        reference_violation_fraction=ref_fraction,
        step_median_ms=float(np.median(per_step)) if per_step.size else float("nan"),
        step_p99_ms=float(np.percentile(per_step, 99)) if per_step.size else float("nan"),
        governed_share=governed,
        extra_heading_turns=extra,
        straight_heading_wander_turns=wander,
        extra_heading_turns_in_turns=extra - wander,
        straight_track_hold_wander_turns=straight_track_hold_wander_turns(
            log["phase"], track_hold_wander_radps),
    )
