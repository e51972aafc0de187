"""The chance-constraint guarantee checked on a campaign: Table III violations with bounds.

The SMPC promises, for every state j of Table III and every prediction step (the paper's
chance constraint, Section II)

.. math::

    \\mathbb{P}\\{ |\\delta x_j| \\le b_j \\} \\ge 1 - \\epsilon, \\qquad \\epsilon = 0.05,

with confidence ``1 - delta`` (``delta = 1e-3``) over the offline sampling, under its
premises: linear dynamics, q drawn i.i.d. at every step, w i.i.d. in W. A campaign flies the
JSBSim aircraft with q fixed per run, so the log shows how far the promise carries. Counted
from the run CSVs (``dx`` the log's ``d*`` columns, the deviation from the autopilot's
reference trajectory; every 10 Hz row of every completed run one sample):

* **samples pooled**: ``k`` of ``n`` samples with ``|dx_j| > b_j``, share ``k / n`` and its
  one-sided Clopper-Pearson upper bound at confidence ``c``
  (:func:`smpc_autopilot.validation.clopper_pearson_upper`),

  .. math::

      p_u = B^{-1}(c;\\, k + 1,\\, n - k), \\qquad
      P\\{\\mathrm{Bin}(n, p_u) \\le k\\} = 1 - c.

  This bound treats the samples as independent. They are not: successive 0.1 s samples of
  one run are strongly correlated (a deviation lasts several samples; the ``episodes``
  count and ``mean_episode_s`` show by how much), so it is optimistic.
* **runs as the unit**: ``r`` of ``R`` runs have any sample outside, bound
  ``B^{-1}(c; r + 1, R - r)``. Runs are independent (each its own seed), and for any sample
  time t of a run ``P{|dx_j(t)| > b_j} <= P{any sample outside}``, so this bound holds for the
  per-sample probability too without any independence between samples; it is conservative
  (with no run outside it is ``1 - (1 - c)^(1/R)``: below epsilon only from
  ``R >= ln(1 - c) / ln(1 - epsilon)`` runs, 90 at c = 0.99).
* **splits**: the pooled share and bound by guidance phase (log column ``phase``,
  :class:`guidance.waypoints.Phase`: approach, turn, straight, done) and by what served the
  step of the state's loop (``loop_long_kind`` for u, alpha, theta, q, h; ``loop_lat_kind``
  for v, p, r, phi: hard QP, soft QP, feedback; :mod:`campaigns.sil.loop_steps`), where the log
  has the column.
* **verdict** against epsilon, per state (:data:`VERDICTS`): ``met`` (run-unit bound <=
  epsilon), ``met_if_independent`` (pooled bound <= epsilon < run-unit bound),
  ``not_shown`` (share <= epsilon < pooled bound), ``exceeded`` (share > epsilon). Where the
  pooled bound exceeds epsilon a note names the state and where its samples outside are:
  the phase and loop-step kind that hold most of them, and the worst run with its drawn
  parameters.

Only completed runs are counted (as in ``summary.json``); failed runs are listed.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from campaigns.sil.flight_log import atomic_write_text, read_log
from campaigns.sil.loop_steps import KIND_CODES
from campaigns.metrics import DEVIATION_BOUNDS
from campaigns.records import COMPLETED, read_record, run_paths
from campaigns.settings import LOG_DT_S, SettingsError, load_campaign
from campaigns.tables import percent
from guidance.waypoints import Phase
from smpc_autopilot.settings import SMPCSettings
from smpc_autopilot.validation import clopper_pearson_upper

__all__ = ["GuaranteeInputError", "DEFAULT_CONFIDENCE", "VERDICTS", "LONG_DEVIATIONS",
           "CampaignRuns", "load_campaign_runs", "check_guarantee", "write_guarantee",
           "format_guarantee", "verdict"]

#: Default confidence of the Clopper-Pearson bounds.
DEFAULT_CONFIDENCE = 0.99
#: Verdicts against epsilon, best first (module docstring).
VERDICTS = ("met", "met_if_independent", "not_shown", "exceeded")
#: Deviation columns of the longitudinal loop (the rest are lateral).
LONG_DEVIATIONS = ("du_mps", "dalpha_rad", "dtheta_rad", "dq_radps", "dh_m")
#: The log column that says what served each loop's step.
_KIND_COLUMN = {"longitudinal": "loop_long_kind", "lateral": "loop_lat_kind"}
#: Drawn parameters of a run named in a note.
_SPEC_FIELDS = ("mass_scale", "speed_scale", "inertia_scale", "wind_mps")


class GuaranteeInputError(ValueError):
    """A campaign folder that cannot be checked (one line naming the file and the problem)."""


@dataclass(frozen=True)
class CampaignRuns:
    """The completed runs of a campaign folder, read from disk.

    Attributes
    ----------
    folder : Path
    scenario : str or None
        From ``summary.json`` or the first run record's folder (None if unknown).
    records : list of dict
        Run records (``runs/run_NNN.json``) of the completed runs, by index.
    logs : list of FlightLog
        Their 10 Hz logs, same order.
    failed : list of int
        Indices of the runs whose record is not ``completed`` (not counted).
    """

    folder: Path
    scenario: str | None
    records: list
    logs: list
    failed: list


def load_campaign_runs(folder: str | Path) -> CampaignRuns:
    """Read the completed runs of a campaign folder (``runs/run_NNN.json`` + ``.csv``).

    Raises
    ------
    GuaranteeInputError
        No such folder, no run records in it, no completed run, or a log without the
        deviation columns.
    """
    folder = Path(folder)
    if not folder.is_dir():
        raise GuaranteeInputError(f"{folder}: no such campaign folder")
    toml = folder / "campaign.toml"
    if toml.is_file():
        # the campaign's own runs, as its summary counts them (a folder may hold more)
        try:
            planned = load_campaign(toml).runs
        except SettingsError as exc:
            raise GuaranteeInputError(str(exc)) from None
        paths = [p for p in (run_paths(folder, i)[1] for i in range(planned)) if p.is_file()]
    else:
        paths = sorted((folder / "runs").glob("run_*.json"))
    if not paths:
        raise GuaranteeInputError(f"{folder}: no runs (expected runs/run_NNN.json, written by "
                                  "python -m campaigns.run)")
    records, logs, failed = [], [], []
    for path in paths:
        record = read_record(path)
        if record is None:
            raise GuaranteeInputError(f"{path}: not a run record (unreadable JSON)")
        csv_path = path.with_suffix(".csv")
        if record.get("status") != COMPLETED or not csv_path.is_file():
            failed.append(int(record.get("index", -1)))
            continue
        try:
            log = read_log(csv_path)
        except (OSError, ValueError) as exc:
            raise GuaranteeInputError(f"{csv_path}: not a flight log "
                                      f"({str(exc).splitlines()[0]})") from None
        missing = [c for c in (*DEVIATION_BOUNDS, "phase") if c not in log.columns]
        if missing:
            raise GuaranteeInputError(f"{csv_path}: no column {missing[0]} (a cut or old log; "
                                      "the check needs the deviation columns)")
        if len(log) == 0:
            failed.append(int(record.get("index", -1)))
            continue
        records.append(record)
        logs.append(log)
    if not records:
        raise GuaranteeInputError(f"{folder}: no completed run among {len(paths)}")
    scenario = None
    summary_path = folder / "summary.json"
    if summary_path.is_file():
        try:
            scenario = json.loads(summary_path.read_text()).get("scenario")
        except (OSError, json.JSONDecodeError):
            scenario = None
    return CampaignRuns(folder, scenario, records, logs, failed)


def _share_and_bound(k: int, n: int, confidence: float) -> dict:
    """``{"samples", "violations", "violation_share", "upper_bound"}``; null share and bound
    for no sample."""
    if n == 0:
        return {"samples": 0, "violations": 0, "violation_share": None, "upper_bound": None}
    return {"samples": int(n), "violations": int(k), "violation_share": k / n,
            "upper_bound": clopper_pearson_upper(int(k), int(n), confidence)}


def _episodes(outside: np.ndarray) -> int:
    """Maximal runs of consecutive True samples."""
    if outside.size == 0:
        return 0
    return int(outside[0]) + int(np.count_nonzero(outside[1:] & ~outside[:-1]))


def verdict(share: float, upper_bound: float, run_upper_bound: float, epsilon: float) -> str:
    """The verdict of one state against epsilon (module docstring, :data:`VERDICTS`)."""
    if share > epsilon:
        return "exceeded"
    if upper_bound > epsilon:
        return "not_shown"
    if run_upper_bound > epsilon:
        return "met_if_independent"
    return "met"


def _cause(name: str, entry: dict, epsilon: float, records: list) -> str:
    """One sentence on where a state's samples outside are (phase, kind, worst run)."""
    k = entry["violations"]
    parts = [f"{name}: pooled upper bound {entry['upper_bound']:.4f} > epsilon {epsilon:g} "
             f"(share {entry['violation_share']:.4f}, {k} of {entry['samples']} samples)"]
    if k:
        phase, ph = max(entry["by_phase"].items(), key=lambda kv: kv[1]["violations"])
        parts.append(f"{100 * ph['violations'] / k:.0f} % of the samples outside are in the "
                     f"{phase} phase (share {ph['violation_share']:.4f} there, "
                     f"{100 * ph['samples'] / entry['samples']:.0f} % of the samples)")
        if entry["by_kind"]:
            hard = entry["by_kind"]["hard"]["violations"]
            parts.append(f"{100 * (k - hard) / k:.0f} % on loop steps not served by the "
                         "hard QP")
        worst = entry["worst_run"]
        rec = next(r for r in records if r["index"] == worst)
        held = entry["worst_run_violations"]
        spec = ", ".join(f"{f.split('_')[0]} {rec[f]:.2f}" for f in _SPEC_FIELDS if f in rec)
        parts.append(f"run {worst} ({spec}) holds {100 * held / k:.0f} % of them")
    return "; ".join(parts)


@dataclass(frozen=True)
class _Pooled:
    """The samples of a campaign's completed runs, pooled in run order: the logs and
    records, every sample's guidance phase and, per loop, what served its step (``kinds``
    empty when the logs lack the kind columns)."""

    logs: list
    records: list
    phases: np.ndarray
    kinds: dict

    @classmethod
    def of(cls, runs: CampaignRuns) -> _Pooled:
        logs = runs.logs
        with_kinds = all(set(_KIND_COLUMN.values()) <= set(log.columns) for log in logs)
        kinds = ({loop: np.concatenate([log[column] for log in logs]).astype(int)
                  for loop, column in _KIND_COLUMN.items()} if with_kinds else {})
        return cls(logs, runs.records,
                   np.concatenate([log["phase"] for log in logs]).astype(int), kinds)


def _checked_epsilon(confidence: float, epsilon: float | None, design: SMPCSettings
                     ) -> float:
    """``epsilon`` (the design's if None), after checking it and ``confidence``."""
    if not (0.0 < confidence < 1.0):
        raise GuaranteeInputError(f"confidence: expected a number in (0, 1), got {confidence}")
    eps = design.epsilon if epsilon is None else float(epsilon)
    if not (0.0 < eps < 1.0):
        raise GuaranteeInputError(f"epsilon: expected a number in (0, 1), got {eps}")
    return eps


def _state_entry(name: str, bound: float, pooled: _Pooled, confidence: float, eps: float
                 ) -> tuple[dict, np.ndarray]:
    """One state's entry of :func:`check_guarantee` and its share outside in each run."""
    logs, records = pooled.logs, pooled.records
    R = len(logs)
    outside_runs = [np.abs(log[name]) > bound for log in logs]
    outside = np.concatenate(outside_runs)
    n, k = outside.size, int(np.count_nonzero(outside))
    entry = {"bound": bound, **_share_and_bound(k, n, confidence)}
    run_k = np.array([int(np.count_nonzero(o)) for o in outside_runs])
    run_shares = run_k / np.array([o.size for o in outside_runs])
    r = int(np.count_nonzero(run_k))
    worst = int(np.argmax(run_shares))
    episodes = sum(_episodes(o) for o in outside_runs)
    entry.update(
        runs=R, runs_with_violation=r, run_share_with_violation=r / R,
        run_upper_bound=clopper_pearson_upper(r, R, confidence),
        worst_run=int(records[worst]["index"]), worst_run_share=float(run_shares[worst]),
        worst_run_violations=int(run_k[worst]), episodes=episodes,
        mean_episode_s=(k / episodes * LOG_DT_S) if episodes else None)
    phases = pooled.phases
    entry["by_phase"] = {
        p.label: _share_and_bound(int(np.count_nonzero(outside[phases == p])),
                                  int(np.count_nonzero(phases == p)), confidence)
        for p in Phase}
    entry["by_kind"] = {}
    if pooled.kinds:
        kinds = pooled.kinds["longitudinal" if name in LONG_DEVIATIONS else "lateral"]
        entry["by_kind"] = {
            kind: _share_and_bound(int(np.count_nonzero(outside[kinds == code])),
                                   int(np.count_nonzero(kinds == code)), confidence)
            for kind, code in KIND_CODES.items()}
    entry["verdict"] = verdict(entry["violation_share"], entry["upper_bound"],
                               entry["run_upper_bound"], eps)
    entry["note"] = (_cause(name, entry, eps, records) if entry["upper_bound"] > eps
                     else None)
    return entry, run_shares


def _notes(runs: CampaignRuns, states: dict, samples: int, confidence: float, eps: float
           ) -> list:
    """The check's general notes: the samples' correlation, what the run-unit bound can
    show with this many runs, the theory's premise, states over epsilon, failed runs."""
    R = len(runs.logs)
    zero_runs = clopper_pearson_upper(0, R, confidence)
    runs_needed = math.ceil(math.log(1.0 - confidence) / math.log(1.0 - eps))
    notes = [
        f"Successive 0.1 s samples of one run are correlated: a deviation outside the box "
        f"lasts several samples (episodes, mean_episode_s), so the pooled bound, which "
        f"treats the {samples} samples as independent, is optimistic.",
        f"With runs as the unit (any sample outside in a run; runs are independent) the "
        f"bound needs no independence between samples; with {R} runs it is at least "
        f"{zero_runs:.3f} even with no run outside, so it can show epsilon = {eps:g} only "
        f"from {runs_needed} runs at confidence {confidence:g}.",
        "The theory's premise is q drawn i.i.d. at every step on the linear model; a flight "
        "holds mass, speed and inertia fixed for the whole run (python "
        "scripts/validate_smpc.py checks both premises on the linear models).",
    ]
    exceeding = [name for name, e in states.items() if e["upper_bound"] > eps]
    if exceeding:
        notes.append(f"The pooled upper bound exceeds epsilon = {eps:g} for "
                     f"{', '.join(exceeding)}: see each state's note.")
    if runs.failed:
        notes.append(f"{len(runs.failed)} run(s) not completed and not counted: "
                     f"{', '.join(str(i) for i in runs.failed)}.")
    return notes


def check_guarantee(runs: CampaignRuns, confidence: float = DEFAULT_CONFIDENCE,
                    epsilon: float | None = None) -> dict:
    """The guarantee check of a campaign (module docstring) as a JSON-able dict.

    Parameters
    ----------
    runs : CampaignRuns
        From :func:`load_campaign_runs`.
    confidence : float
        Of the one-sided Clopper-Pearson bounds, in (0, 1).
    epsilon : float, optional
        Admissible violation probability (default: the design's, ``SMPCSettings().epsilon``).

    Returns
    -------
    dict
        ``{"campaign", "scenario", "epsilon", "delta", "confidence", "runs", "failed_runs",
        "samples", "sample_period_s", "states": {NAME: {...}}, "per_run": [...],
        "notes": [...]}``; each state has ``bound``, ``samples``, ``violations``,
        ``violation_share``, ``upper_bound``, ``runs``, ``runs_with_violation``,
        ``run_share_with_violation``, ``run_upper_bound``, ``worst_run``,
        ``worst_run_share``, ``worst_run_violations``, ``episodes``, ``mean_episode_s``,
        ``by_phase``, ``by_kind`` (empty when the logs lack the kind columns), ``verdict``
        and ``note`` (null unless the pooled bound exceeds epsilon).
    """
    design = SMPCSettings()
    eps = _checked_epsilon(confidence, epsilon, design)
    pooled = _Pooled.of(runs)
    states = {}
    per_run = [{"index": int(rec["index"]), "samples": len(log), "shares": {}}
               for rec, log in zip(pooled.records, pooled.logs)]
    for name, bound in DEVIATION_BOUNDS.items():
        states[name], run_shares = _state_entry(name, bound, pooled, confidence, eps)
        for one, share in zip(per_run, run_shares):
            one["shares"][name] = float(share)
    samples = int(pooled.phases.size)
    return {"campaign": str(runs.folder), "scenario": runs.scenario, "epsilon": eps,
            "delta": design.delta, "confidence": confidence, "runs": len(pooled.logs),
            "failed_runs": list(runs.failed), "samples": samples,
            "sample_period_s": LOG_DT_S, "states": states, "per_run": per_run,
            "notes": _notes(runs, states, samples, confidence, eps)}


def write_guarantee(folder: str | Path, confidence: float = DEFAULT_CONFIDENCE) -> Path:
    """Check the campaign in ``folder`` and write ``folder/guarantee.json`` atomically."""
    result = check_guarantee(load_campaign_runs(folder), confidence)
    path = Path(folder) / "guarantee.json"
    atomic_write_text(path, json.dumps(result, indent=1) + "\n")
    return path


def _pct(value) -> str:
    return percent(value, ".2f")


def format_guarantee(result: dict) -> str:
    """The check as text: one table row per state, the splits, the verdicts and notes."""
    c, eps = result["confidence"], result["epsilon"]
    lines = [f"{result['campaign']}: {result['runs']} completed runs, {result['samples']} "
             f"samples at {result['sample_period_s']:g} s; epsilon {eps:g}, one-sided "
             f"Clopper-Pearson bounds at confidence {c:g} (shares in %)",
             f"{'state':>11} {'bound':>6} {'share':>7} {'upper':>7} {'runs out':>9} "
             f"{'run upper':>9} {'worst run':>10} {'turn':>7} {'straight':>8} {'hard':>7} "
             f"{'soft':>7} {'feedback':>8}  verdict"]
    for name, e in result["states"].items():
        kinds = e["by_kind"] or {}

        def kind(k):
            return _pct((kinds.get(k) or {}).get("violation_share"))

        lines.append(
            f"{name:>11} {e['bound']:>6g} {_pct(e['violation_share']):>7} "
            f"{_pct(e['upper_bound']):>7} {e['runs_with_violation']:>4}/{e['runs']:<4} "
            f"{_pct(e['run_upper_bound']):>9} {_pct(e['worst_run_share']):>10} "
            f"{_pct(e['by_phase']['turn']['violation_share']):>7} "
            f"{_pct(e['by_phase']['straight']['violation_share']):>8} {kind('hard'):>7} "
            f"{kind('soft'):>7} {kind('feedback'):>8}  {e['verdict']}")
    for name, e in result["states"].items():
        if e["note"]:
            lines.append(f"note: {e['note']}")
    lines += [f"note: {n}" for n in result["notes"]]
    return "\n".join(lines)
