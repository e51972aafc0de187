"""The chance-constraint guarantee checked on a design's own linear models (``python
scripts/validate_smpc.py``): independent runs from states drawn in the first-step set, each
premise (``"iid"``, ``"fixed"``) on the same start states and noise
(:mod:`~smpc_autopilot.validation.linear_check_runs`), per state and prediction step the
violation share with its one-sided Clopper-Pearson bound
(:func:`~smpc_autopilot.validation.binomial.clopper_pearson_upper`), and the QP's infeasible
share along the way.
"""

from __future__ import annotations

import os
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict
from functools import reduce

import numpy as np

from .binomial import clopper_pearson_upper
from .notes import linear_check_notes
from .linear_check_runs import ChunkCounts, PremiseCounts, run_chunk
from .linear_check_settings import PREMISES, LinearCheckError, LinearCheckSettings
from .linear_plant import deviation_names

__all__ = ["linear_monte_carlo"]


def _verdict(share: float, upper: float, epsilon: float) -> str:
    if share > epsilon:
        return "exceeded"
    return "met" if upper <= epsilon else "not_shown"


def _step_table(counts: np.ndarray, runs: int, names: tuple, confidence: float,
                epsilon: float | None, max_ratio: np.ndarray | None = None) -> dict:
    """Per name: the worst prediction step's share and the largest per-step bound (and
    ``max_abs_over_bound``, the largest ``|dx_j| / box_j`` seen, when given).

    Each step's count is binomial in the independent runs, so each step's bound holds at
    confidence c, and the largest of them bounds ``max_l p_l`` at confidence c (the bound of
    the step with the largest p alone already does)."""
    out = {}
    for j, name in enumerate(names):
        k = counts[:, j]
        upper = [clopper_pearson_upper(int(x), runs, confidence) for x in k]
        worst = int(np.argmax(k))
        entry = {"violation_share": float(k[worst] / runs), "upper_bound": float(max(upper)),
                 "worst_step": worst + 1, "violations": int(k.sum()),
                 "pooled_share": float(k.sum() / (runs * len(k))),
                 "by_step": {"violations": k.tolist(), "violation_share": (k / runs).tolist(),
                             "upper_bound": upper}}
        if max_ratio is not None:
            entry["max_abs_over_bound"] = float(max_ratio[j])
        if epsilon is not None:
            entry["verdict"] = _verdict(entry["violation_share"], entry["upper_bound"], epsilon)
        out[name] = entry
    return out


def _chunks(runs: int, workers: int) -> list[tuple[int, int]]:
    """``(first, count)`` of each worker's runs (0 workers: one per core)."""
    workers = max(1, min(int(workers) or (os.cpu_count() or 1), runs))
    bounds = np.linspace(0, runs, workers + 1).round().astype(int)
    return [(int(a), int(b - a)) for a, b in zip(bounds[:-1], bounds[1:]) if b > a]


def _fly_chunks(loops: tuple, cfg: LinearCheckSettings, chunks: list) -> ChunkCounts:
    """Every chunk's runs (in worker processes when more than one), merged."""
    if len(chunks) == 1:
        parts = [run_chunk(loops, cfg, *chunks[0])]
    else:
        with ProcessPoolExecutor(max_workers=len(chunks)) as pool:
            parts = list(pool.map(run_chunk, [loops] * len(chunks), [cfg] * len(chunks),
                                  *zip(*chunks)))
    return reduce(ChunkCounts.merged, parts)


def _infeasible_table(counts: PremiseCounts, loops: tuple, cfg: LinearCheckSettings,
                      steps_total: int) -> dict:
    """Per loop: the closed-loop steps and runs the hard QP did not serve, with bounds."""
    infeasible = {}
    for i, lp in enumerate(loops):
        k = int(counts.infeasible[i].sum())
        r = int(counts.runs_with_infeasible[i])
        infeasible[lp.name] = {
            "steps": steps_total, "infeasible": k, "infeasible_share": k / steps_total,
            "upper_bound": clopper_pearson_upper(k, steps_total, cfg.confidence),
            "runs_with_infeasible": r,
            "run_upper_bound": clopper_pearson_upper(r, cfg.runs, cfg.confidence),
            "by_step": counts.infeasible[i].tolist(),
            "status": dict(sorted(counts.status[i].items()))}
    return infeasible


def _premise_result(premise: str, counts: PremiseCounts, loops: tuple,
                    cfg: LinearCheckSettings, steps: int, epsilon: float) -> dict:
    """One premise's part of :func:`linear_monte_carlo`'s result."""
    names = sum((deviation_names(lp) for lp in loops), ())
    inputs = sum((tuple(lp.inputs) for lp in loops), ())
    steps_total = cfg.runs * steps
    infeasible = _infeasible_table(counts, loops, cfg, steps_total)
    closed = _step_table(counts.closed, cfg.runs, names, cfg.confidence, epsilon,
                         counts.closed_max_ratio)
    for j, name in enumerate(names):
        closed[name]["violations_after_fallback"] = int(counts.closed_after_fallback[j])
    return {
        "premise": PREMISES[premise], "runs": cfg.runs, "steps": steps,
        "states": closed,
        "infeasible_share": float(counts.infeasible.sum() / (len(loops) * steps_total)),
        "infeasible": infeasible,
        "prediction": {
            "steps": loops[0].horizon_steps,
            "states": _step_table(counts.prediction, cfg.runs, names, cfg.confidence,
                                  epsilon, counts.prediction_max_ratio),
            "inputs": _step_table(counts.prediction_inputs, cfg.runs, inputs,
                                  cfg.confidence, epsilon)}}


def linear_monte_carlo(longitudinal, lateral, settings: LinearCheckSettings | None = None,
                       epsilon: float = 0.05, workers: int = 1) -> dict:
    """The chance-constraint guarantee checked on the design's own linear models.

    Each of ``runs`` independent runs draws, for each loop, a start state ``dx_0`` in the
    first-step set (:class:`LinearCheckSettings`), a sequence ``s_0 .. s_{L-1}`` uniform on
    [-1, 1]^3 (q, shared by the loops: one aircraft) and ``w_k`` uniform in the design's W,
    and flies each premise on the same draws: ``"iid"`` with ``A(s_k), B(s_k)`` at step k,
    ``"fixed"`` with ``A(s_0), B(s_0)`` throughout
    (:func:`~smpc_autopilot.validation.linear_plant.model_at`):

    * **closed loop**, k = 0 .. steps - 1, the paper's step
      (:meth:`~smpc_autopilot.autopilot.LoopController.regulate`: hard QP, else ``K dx``),

      .. math:: \\delta x_{k+1} = A(q_k)\\delta x_k + B(q_k)(\\mathrm{sat}(u_t + K\\delta x_k
                + v^*_{0|k}) - u_t) + w_k;

      a step whose hard QP was not solved is counted infeasible;
    * **prediction**, l = 0 .. T - 1, the policy of the first QP flown open loop,
      ``u_l = K dx_l + v*_{l|0}`` without saturation: the quantity the sampled constraints
      bound (``P{|dx_{l|0}| <= box} >= 1 - epsilon`` per step and state; inputs likewise).

    Per state and step, the count of runs with ``|dx_j| > box_j`` is binomial in the runs,
    and gets its share and one-sided Clopper-Pearson bound (per step; the table gives the
    worst step's share and the largest bound over the steps).

    Returns
    -------
    dict
        JSON-able: settings, ``epsilon``, and per premise ``"states"`` (closed loop;
        ``{NAME: {"violation_share", "upper_bound", "worst_step", "verdict", "by_step", ...}}``,
        NAME from :func:`~smpc_autopilot.validation.linear_plant.deviation_names`),
        ``"infeasible_share"`` (closed-loop loop steps the hard QP did not serve, both
        loops), ``"infeasible"`` per loop, ``"prediction"`` (``"states"`` and ``"inputs"``);
        ``"start"`` (draws per accepted start state).
    """
    cfg = settings or LinearCheckSettings()
    loops = (longitudinal, lateral)
    if longitudinal.horizon_steps != lateral.horizon_steps:
        raise LinearCheckError("the loops' horizons differ")
    K = cfg.steps or longitudinal.horizon_steps
    t0 = time.perf_counter()
    chunks = _chunks(cfg.runs, workers)
    total = _fly_chunks(loops, cfg, chunks)
    result = {"settings": {**asdict(cfg), "steps": K}, "epsilon": epsilon,
              "confidence": cfg.confidence,
              "noise_halfwidth": {n: w for lp in loops for n, w in
                                  zip(deviation_names(lp), lp.info["noise_halfwidth_used"])},
              "start": {lp.name: {"draws_per_start": float(total.start_draws[i] / cfg.runs)}
                        for i, lp in enumerate(loops)}}
    for premise, counts in total.premises.items():
        result[premise] = _premise_result(premise, counts, loops, cfg, K, epsilon)
    result["notes"] = linear_check_notes(result)
    result["wall_time_s"] = time.perf_counter() - t0
    result["workers"] = len(chunks)
    return result
