"""Closed-loop checks of a loop design on its own linear models (no JSBSim).

The plant is the design's uncertain linear model with q drawn i.i.d. per step (the theory's
assumption) or held constant per run (physical), and w uniform in the noise box:

    dx_{k+1} = A(q_k) dx_k + B(q_k) du_k + w_k,   du_k = sat(u_trim + K dx_k + v*_0) - u_trim,

A(q), B(q) the design's interpolant of its grid models (:func:`model_at`).

* :func:`simulate_loop`: one long trajectory of one loop; per state the empirical frequency
  of |dx_k| > box_k with a Clopper-Pearson interval, and the number of steps whose QP was
  infeasible (recursive feasibility).
* :func:`linear_monte_carlo`: the guarantee check of both loops (``python
  scripts/validate_smpc.py``): independent runs from states drawn in the first-step set, each
  premise (``"iid"``, ``"fixed"``) on the same start states and noise, per state and
  prediction step the violation share with its one-sided Clopper-Pearson bound
  (:func:`clopper_pearson_upper`), and the QP's infeasible share along the way.
"""

from __future__ import annotations

import math
import os
import time
from collections import Counter
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass

import numpy as np
from scipy.special import betaincinv

from .autopilot import LoopController
from .uncertainty import hat_weights

__all__ = ["ClosedLoopResult", "simulate_loop", "clopper_pearson", "clopper_pearson_upper",
           "model_at", "grid_points_per_axis", "deviation_names", "PREMISES",
           "LinearCheckSettings", "LinearCheckError", "linear_monte_carlo"]


def clopper_pearson(k: int, n: int, confidence: float = 0.99) -> tuple[float, float]:
    """Two-sided exact binomial confidence interval of k successes in n trials."""
    a = 1.0 - confidence
    lo = 0.0 if k == 0 else float(betaincinv(k, n - k + 1, a / 2))
    hi = 1.0 if k == n else float(betaincinv(k + 1, n - k, 1 - a / 2))
    return lo, hi


def clopper_pearson_upper(k: int, n: int, confidence: float = 0.99) -> float:
    r"""One-sided exact (Clopper-Pearson) upper confidence bound of a binomial probability.

    For ``k`` successes in ``n`` independent trials the bound at confidence ``c`` is the
    p at which ``k`` or fewer successes have probability ``1 - c``:

    .. math::

        p_u = B^{-1}(c;\, k + 1,\, n - k), \qquad
        \sum_{i=0}^{k} \binom{n}{i} p_u^i (1 - p_u)^{n-i} = 1 - c,

    the c-quantile of the Beta(k + 1, n - k) distribution; ``p_u = 1`` for ``k = n`` and
    ``p_u = 1 - (1 - c)^{1/n}`` for ``k = 0``. ``P{p <= p_u} >= c`` for every true p.
    """
    k, n = int(k), int(n)
    if n < 1 or not (0 <= k <= n):
        raise ValueError(f"clopper_pearson_upper: need 0 <= k <= n and n >= 1, got k={k}, n={n}")
    if not (0.0 < confidence < 1.0):
        raise ValueError(f"clopper_pearson_upper: confidence must be in (0, 1), got {confidence}")
    if k == n:
        return 1.0
    return float(betaincinv(k + 1, n - k, confidence))


def grid_points_per_axis(loop) -> int:
    """Grid points per uncertainty axis of a loop design (G = g**3 grid models)."""
    return int(round(loop.A_grid.shape[0] ** (1.0 / 3.0)))


def model_at(loop, s: np.ndarray, g: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    r"""A(q), B(q) of a loop design at the normalized parameter ``s`` in [-1, 1]^3:

    .. math:: A(s) = \sum_g \lambda_g(s) A_g, \qquad B(s) = \sum_g \lambda_g(s) B_g,

    lambda the trilinear hat weights (:func:`~smpc_autopilot.uncertainty.hat_weights`) on the
    design's grid models, as the offline sampling draws them."""
    lam = hat_weights(np.asarray(s, float)[None, :], g or grid_points_per_axis(loop))[0]
    G, n, m = loop.B_grid.shape
    return ((lam @ loop.A_grid.reshape(G, -1)).reshape(n, n),
            (lam @ loop.B_grid.reshape(G, -1)).reshape(n, m))


@dataclass(frozen=True)
class ClosedLoopResult:
    """Outcome of :func:`simulate_loop`.

    Attributes
    ----------
    steps : int
    infeasible_steps : int
        Steps whose QP was not solved (fallback applied).
    violations : ndarray (n,)
        Steps with |dx_k| > box_k, per state (k >= 1).
    violation_rate : ndarray (n,)
    violation_ci : ndarray (n, 2)
        99 % Clopper-Pearson interval of each rate.
    solve_times_s : ndarray
    dx_history : ndarray (steps, n)
        The deviation at which each QP was solved (a replayable QP sequence).
    """

    steps: int
    infeasible_steps: int
    violations: np.ndarray
    violation_rate: np.ndarray
    violation_ci: np.ndarray
    solve_times_s: np.ndarray
    dx_history: np.ndarray

    def report(self, states: tuple, epsilon: float) -> str:
        lines = [f"steps {self.steps}, infeasible QPs {self.infeasible_steps}"]
        for k, name in enumerate(states):
            lo, hi = self.violation_ci[k]
            lines.append(f"  {name:>6}: violation {self.violation_rate[k]:.4f} "
                         f"(99% CI [{lo:.4f}, {hi:.4f}]) vs epsilon {epsilon}")
        return "\n".join(lines)


def simulate_loop(loop, steps: int, rng: np.random.Generator, noise: np.ndarray,
                  dx0: np.ndarray | None = None, q_per_step: bool = True,
                  backend: str = "daqp", fraction_g: int | None = None,
                  soft_fallback: bool = False) -> ClosedLoopResult:
    """Run the loop's controller on its uncertain linear model; see the module docstring.

    ``noise`` is the half-width of the uniform w (the design's ``info["noise_halfwidth_used"]``).
    """
    ctl = LoopController(loop, backend, soft_fallback=soft_fallback)
    n = loop.n
    g = fraction_g or grid_points_per_axis(loop)
    dx = np.zeros(n) if dx0 is None else np.asarray(dx0, float).copy()
    r = loop.x_trim
    viol = np.zeros(n, dtype=int)
    infeasible = 0
    times = np.zeros(steps)
    hist = np.zeros((steps, n))
    s = rng.uniform(-1.0, 1.0, 3)
    for k in range(steps):
        hist[k] = dx
        u, rec = ctl.step(r + dx, r)
        infeasible += int(rec.fallback)
        times[k] = rec.solve_time_s
        if q_per_step:
            s = rng.uniform(-1.0, 1.0, 3)
        A, B = model_at(loop, s, g)
        w = rng.uniform(-1.0, 1.0, n) * noise
        dx = A @ dx + B @ (u - loop.u_trim) + w
        viol += (np.abs(dx) > loop.state_box).astype(int)
    rate = viol / steps
    ci = np.array([clopper_pearson(int(v), steps) for v in viol])
    return ClosedLoopResult(steps=steps, infeasible_steps=infeasible, violations=viol,
                            violation_rate=rate, violation_ci=ci, solve_times_s=times,
                            dx_history=hist)


# ---------------------------------------------------------------------------- guarantee check
#: The two premises of :func:`linear_monte_carlo`: how q is drawn.
PREMISES: dict[str, str] = {
    "iid": "q drawn i.i.d. at every step (the theory's premise)",
    "fixed": "q drawn once per run and held (the flight's premise)",
}

#: Suffix of a state's deviation name by its SI unit (the flight log's ``d*`` columns).
_UNIT_SUFFIX = {"m/s": "mps", "rad": "rad", "rad/s": "radps", "m": "m"}


def deviation_names(loop) -> tuple[str, ...]:
    """The flight log's name of each state deviation of a loop, ``d<state>_<unit>``
    (``du_mps``, ``dq_radps``, ``dphi_rad``; units of :mod:`aircraft.linear_models`); a
    state of unknown unit is ``d<state>``."""
    from aircraft.linear_models import (LATERAL_STATE_UNITS, LATERAL_STATES,
                                        LONGITUDINAL_STATE_UNITS, LONGITUDINAL_STATES)

    units = dict(zip(LONGITUDINAL_STATES + LATERAL_STATES,
                     LONGITUDINAL_STATE_UNITS + LATERAL_STATE_UNITS))
    return tuple(f"d{s}_{_UNIT_SUFFIX[units[s]]}" if units.get(s) in _UNIT_SUFFIX else f"d{s}"
                 for s in loop.states)


class LinearCheckError(ValueError):
    """A setting of the linear guarantee check is out of range (one line, names it)."""


@dataclass(frozen=True)
class LinearCheckSettings:
    """Settings of :func:`linear_monte_carlo`.

    Attributes
    ----------
    runs : int
        Independent runs per premise (the unit of every bound).
    steps : int
        Closed-loop steps per run (prediction steps 1 .. steps); 0: the design's horizon T.
    start_fraction : float
        Start states are drawn uniformly in ``start_fraction * box`` (Table III's box) and
        kept when the hard QP is feasible there: uniform on that box's part of the
        first-step set (the states from which the QP with D and D_R is feasible).
    confidence : float
        Of the one-sided Clopper-Pearson bounds, in (0, 1).
    seed : int
        Root of ``SeedSequence(seed).spawn(runs)``: run i's start states, q and w come from
        child i, whatever the number of runs or workers.
    backend : str
        QP solver, ``"piqp"`` or ``"daqp"``.
    max_start_draws : int
        Draws allowed to find one feasible start state of a loop.
    """

    runs: int = 1000
    steps: int = 0
    start_fraction: float = 0.25
    confidence: float = 0.99
    seed: int = 0
    backend: str = "piqp"
    max_start_draws: int = 10_000

    def __post_init__(self) -> None:
        if isinstance(self.runs, bool) or not isinstance(self.runs, int) or self.runs < 1:
            raise LinearCheckError(f"runs: expected an integer >= 1, got {self.runs!r}")
        if isinstance(self.steps, bool) or not isinstance(self.steps, int) or self.steps < 0:
            raise LinearCheckError(f"steps: expected an integer >= 0 (0: the horizon), "
                                   f"got {self.steps!r}")
        if not (math.isfinite(self.start_fraction) and 0.0 < self.start_fraction <= 1.0):
            raise LinearCheckError(f"start-fraction: expected a number in (0, 1], "
                                   f"got {self.start_fraction!r}")
        if not (0.0 < self.confidence < 1.0):
            raise LinearCheckError(f"confidence: expected a number in (0, 1), "
                                   f"got {self.confidence!r}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise LinearCheckError(f"seed: expected an integer >= 0, got {self.seed!r}")
        if self.backend not in ("piqp", "daqp"):
            raise LinearCheckError(f"backend: expected piqp or daqp, got {self.backend!r}")
        if self.max_start_draws < 1:
            raise LinearCheckError(f"max_start_draws: expected >= 1, got {self.max_start_draws}")


def _feasible_start(ctl: LoopController, rng: np.random.Generator, fraction: float,
                    max_draws: int):
    """(dx0, QP solution at dx0, draws): dx0 uniform in ``fraction * box`` with a feasible
    hard QP (rejection)."""
    loop = ctl.loop
    for draw in range(1, max_draws + 1):
        dx = rng.uniform(-1.0, 1.0, loop.n) * fraction * loop.state_box
        sol = ctl.qp.solve(dx)
        if sol.ok:
            return dx, sol, draw
    raise LinearCheckError(f"{loop.name}: no start state with a feasible QP in "
                           f"{max_draws} draws in {fraction:g} x the box: lower start-fraction")


def _run_chunk(loops: tuple, cfg: LinearCheckSettings, first: int, count: int) -> dict:
    """Fly runs ``first .. first + count - 1`` of both premises (see :func:`linear_monte_carlo`)
    and return their counts (plain arrays, picklable)."""
    K = cfg.steps or loops[0].horizon_steps
    T = loops[0].horizon_steps
    L = max(K, T)
    g = grid_points_per_axis(loops[0])
    offsets = np.cumsum([0] + [lp.n for lp in loops])
    in_off = np.cumsum([0] + [lp.m for lp in loops])
    n_tot, m_tot = offsets[-1], in_off[-1]
    out = {p: {"closed": np.zeros((K, n_tot), int),
               "prediction": np.zeros((T, n_tot), int),
               "prediction_inputs": np.zeros((T, m_tot), int),
               "closed_max_ratio": np.zeros(n_tot), "prediction_max_ratio": np.zeros(n_tot),
               "closed_after_fallback": np.zeros(n_tot, int),
               "infeasible": np.zeros((len(loops), K), int),
               "runs_with_infeasible": np.zeros(len(loops), int),
               "status": [Counter() for _ in loops]} for p in PREMISES}
    start_draws = np.zeros(len(loops), int)
    children = np.random.SeedSequence(cfg.seed).spawn(first + count)[first:]
    for child in children:
        # fresh solvers per run: a solve depends on the solver's history only within the run,
        # so a run gives the same numbers in any chunk (any number of workers)
        ctls = [LoopController(loop, cfg.backend, soft_fallback=False) for loop in loops]
        rng_start, rng_q, rng_w = (np.random.default_rng(c) for c in child.spawn(3))
        starts = []
        for i, ctl in enumerate(ctls):
            dx0, sol0, draws = _feasible_start(ctl, rng_start, cfg.start_fraction,
                                               cfg.max_start_draws)
            starts.append((dx0, sol0.v))
            start_draws[i] += draws
        s_steps = rng_q.uniform(-1.0, 1.0, (L, 3))
        w_steps = [rng_w.uniform(-1.0, 1.0, (L, lp.n)) * np.asarray(
            lp.info["noise_halfwidth_used"], float) for lp in loops]
        for premise, counts in out.items():
            for i, (ctl, loop) in enumerate(zip(ctls, loops)):
                if premise == "iid":
                    models = [model_at(loop, s, g) for s in s_steps]
                else:
                    models = [model_at(loop, s_steps[0], g)] * L
                cols = slice(offsets[i], offsets[i + 1])
                box = loop.state_box
                dx0, v0 = starts[i]
                u_lo, u_hi = loop.u_min - loop.u_trim, loop.u_max - loop.u_trim
                # the prediction: the policy u_l = K dx_l + v*_l of the QP at dx0, open loop
                dx = dx0.copy()
                for ell in range(T):
                    du = loop.K @ dx + v0[ell * loop.m:(ell + 1) * loop.m]
                    counts["prediction_inputs"][ell, in_off[i]:in_off[i + 1]] += (
                        (du < u_lo) | (du > u_hi))
                    A, B = models[ell]
                    dx = A @ dx + B @ du + w_steps[i][ell]
                    ratio = np.abs(dx) / box
                    counts["prediction"][ell, cols] += ratio > 1.0
                    np.maximum(counts["prediction_max_ratio"][cols], ratio,
                               out=counts["prediction_max_ratio"][cols])
                # the closed loop: the paper's step (hard QP, else K dx) at every step
                dx = dx0.copy()
                any_infeasible = False
                for k in range(K):
                    u, rec = ctl.regulate(loop.x_trim + dx, loop.x_trim)
                    counts["status"][i][rec.status] += 1
                    if rec.fallback:
                        counts["infeasible"][i, k] += 1
                        any_infeasible = True
                    A, B = models[k]
                    dx = A @ dx + B @ (u - loop.u_trim) + w_steps[i][k]
                    ratio = np.abs(dx) / box
                    counts["closed"][k, cols] += ratio > 1.0
                    if any_infeasible:
                        counts["closed_after_fallback"][cols] += ratio > 1.0
                    np.maximum(counts["closed_max_ratio"][cols], ratio,
                               out=counts["closed_max_ratio"][cols])
                counts["runs_with_infeasible"][i] += any_infeasible
    return {"premises": out, "start_draws": start_draws}


def _merge(parts: list[dict]) -> dict:
    total = parts[0]
    for part in parts[1:]:
        for premise, counts in part["premises"].items():
            into = total["premises"][premise]
            for key, value in counts.items():
                if key == "status":
                    for a, b in zip(into[key], value):
                        a.update(b)
                elif key.endswith("max_ratio"):  # a maximum, not a count
                    into[key] = np.maximum(into[key], value)
                else:
                    into[key] = into[key] + value
        total["start_draws"] = total["start_draws"] + part["start_draws"]
    return total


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


def linear_monte_carlo(longitudinal, lateral, settings: LinearCheckSettings | None = None,
                       epsilon: float = 0.05, workers: int = 1) -> dict:
    """The chance-constraint guarantee checked on the design's own linear models.

    Each of ``runs`` independent runs draws, for each loop, a start state ``dx_0`` in the
    first-step set (:class:`LinearCheckSettings`), a sequence ``s_0 .. s_{L-1}`` uniform on
    [-1, 1]^3 (q, shared by the loops: one aircraft) and ``w_k`` uniform in the design's W,
    and flies each premise on the same draws: ``"iid"`` with ``A(s_k), B(s_k)`` at step k,
    ``"fixed"`` with ``A(s_0), B(s_0)`` throughout (:func:`model_at`):

    * **closed loop**, k = 0 .. steps - 1, the paper's step
      (:meth:`~smpc_autopilot.autopilot.LoopController.regulate`: hard QP, else ``K dx``),

      .. math:: \\delta x_{k+1} = A(q_k)\\delta x_k + B(q_k)(\\mathrm{sat}(u_t + K\\delta x_k
                + v^*_{0|k}) - u_t) + w_k;

      a step whose hard QP was not solved is counted infeasible;
    * **prediction**, l = 0 .. T - 1, the policy of the first QP flown open loop,
      ``u_l = K dx_l + v*_{l|0}`` without saturation: the quantity the sampled constraints
      bound (``P{|dx_{l|0}| <= box} >= 1 - epsilon`` per step and state; inputs likewise).

    Per state and step, the count of runs with ``|dx_j| > box_j`` is binomial in the runs,
    and gets its share and one-sided Clopper-Pearson bound (:func:`_step_table`).

    Returns
    -------
    dict
        JSON-able: settings, ``epsilon``, and per premise ``"states"`` (closed loop;
        ``{NAME: {"violation_share", "upper_bound", "worst_step", "verdict", "by_step", ...}}``,
        NAME from :func:`deviation_names`), ``"infeasible_share"`` (closed-loop loop steps
        the hard QP did not serve, both loops), ``"infeasible"`` per loop, ``"prediction"``
        (``"states"`` and ``"inputs"``); ``"start"`` (draws per accepted start state).
    """
    cfg = settings or LinearCheckSettings()
    loops = (longitudinal, lateral)
    if longitudinal.horizon_steps != lateral.horizon_steps:
        raise LinearCheckError("the loops' horizons differ")
    K = cfg.steps or longitudinal.horizon_steps
    t0 = time.perf_counter()
    workers = max(1, min(int(workers) or (os.cpu_count() or 1), cfg.runs))
    bounds = np.linspace(0, cfg.runs, workers + 1).round().astype(int)
    chunks = [(int(a), int(b - a)) for a, b in zip(bounds[:-1], bounds[1:]) if b > a]
    if len(chunks) == 1:
        parts = [_run_chunk(loops, cfg, *chunks[0])]
    else:
        with ProcessPoolExecutor(max_workers=len(chunks)) as pool:
            parts = list(pool.map(_run_chunk, [loops] * len(chunks), [cfg] * len(chunks),
                                  *zip(*chunks)))
    total = _merge(parts)
    names = sum((deviation_names(lp) for lp in loops), ())
    inputs = sum((tuple(lp.inputs) for lp in loops), ())
    result = {"settings": {**asdict(cfg), "steps": K}, "epsilon": epsilon,
              "confidence": cfg.confidence,
              "noise_halfwidth": {n: w for lp in loops for n, w in
                                  zip(deviation_names(lp), lp.info["noise_halfwidth_used"])},
              "start": {lp.name: {"draws_per_start": float(total["start_draws"][i] / cfg.runs)}
                        for i, lp in enumerate(loops)}}
    for premise, counts in total["premises"].items():
        steps_total = cfg.runs * K
        infeasible = {}
        for i, lp in enumerate(loops):
            k = int(counts["infeasible"][i].sum())
            r = int(counts["runs_with_infeasible"][i])
            infeasible[lp.name] = {
                "steps": steps_total, "infeasible": k, "infeasible_share": k / steps_total,
                "upper_bound": clopper_pearson_upper(k, steps_total, cfg.confidence),
                "runs_with_infeasible": r,
                "run_upper_bound": clopper_pearson_upper(r, cfg.runs, cfg.confidence),
                "by_step": counts["infeasible"][i].tolist(),
                "status": dict(sorted(counts["status"][i].items()))}
        closed = _step_table(counts["closed"], cfg.runs, names, cfg.confidence, epsilon,
                             counts["closed_max_ratio"])
        for j, name in enumerate(names):
            closed[name]["violations_after_fallback"] = int(counts["closed_after_fallback"][j])
        result[premise] = {
            "premise": PREMISES[premise], "runs": cfg.runs, "steps": K,
            "states": closed,
            "infeasible_share": float(counts["infeasible"].sum() / (len(loops) * steps_total)),
            "infeasible": infeasible,
            "prediction": {
                "steps": longitudinal.horizon_steps,
                "states": _step_table(counts["prediction"], cfg.runs, names, cfg.confidence,
                                      epsilon, counts["prediction_max_ratio"]),
                "inputs": _step_table(counts["prediction_inputs"], cfg.runs, inputs,
                                      cfg.confidence, epsilon)}}
    result["notes"] = linear_check_notes(result)
    result["wall_time_s"] = time.perf_counter() - t0
    result["workers"] = len(chunks)
    return result


def linear_check_notes(result: dict) -> list[str]:
    """Plain sentences on a :func:`linear_monte_carlo` result: every state and input whose
    bound exceeds epsilon, named with where its violations are (after a step the hard QP did
    not serve, at which step), and the premises' infeasible shares."""
    eps, notes = result["epsilon"], []
    runs, conf = result["settings"]["runs"], result["confidence"]
    floor = clopper_pearson_upper(0, runs, conf)
    if floor > eps:
        needed = math.ceil(math.log(1.0 - conf) / math.log(1.0 - eps))
        notes.append(f"With {runs} runs even a step with no run outside has the bound "
                     f"{floor:.4f} > epsilon {eps:g}: {needed} runs are needed to show epsilon "
                     f"at confidence {conf:g}.")
    for premise in PREMISES:
        res = result[premise]
        for part, table in (("closed loop", res["states"]),
                            ("prediction", res["prediction"]["states"]),
                            ("prediction input", res["prediction"]["inputs"])):
            for name, e in table.items():
                if e["upper_bound"] <= eps or e["violations"] == 0:
                    continue
                why = ""
                if "violations_after_fallback" in e:
                    why = (f"; {100 * e['violations_after_fallback'] / e['violations']:.0f} % "
                           "of its violations come after a step the hard QP did not serve "
                           "(K dx applied)")
                notes.append(f"{premise}, {part}: {name} upper bound {e['upper_bound']:.4f} > "
                             f"epsilon {eps:g} (share {e['violation_share']:.4f} at step "
                             f"{e['worst_step']}){why}.")
        for loop, inf in res["infeasible"].items():
            if inf["infeasible"]:
                notes.append(f"{premise}: the {loop} hard QP was not solved on "
                             f"{inf['infeasible']} of {inf['steps']} steps "
                             f"({100 * inf['infeasible_share']:.2f} %, in "
                             f"{inf['runs_with_infeasible']} of {res['runs']} runs): recursive "
                             "feasibility does not hold empirically; those steps apply K dx.")
    if all(e["upper_bound"] <= eps for premise in PREMISES
           for table in (result[premise]["states"], result[premise]["prediction"]["states"],
                         result[premise]["prediction"]["inputs"]) for e in table.values()):
        notes.append(f"Every state's and input's upper bound is within epsilon = {eps:g} at "
                     f"every step, under both premises.")
    return notes
