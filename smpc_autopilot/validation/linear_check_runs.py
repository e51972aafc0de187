"""The runs of the linear guarantee check (:mod:`~smpc_autopilot.validation.linear_check`):
a chunk of independent runs flown under both premises, and what they count.

Run i draws everything from child i of ``SeedSequence(seed).spawn(runs)`` (start states, q,
w) and builds fresh controllers, so a run gives the same counts in any chunk: the chunks of
any number of workers merge to the same totals (:meth:`ChunkCounts.merged`).
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, fields
from typing import NamedTuple

import numpy as np

from ..autopilot import LoopController
from .linear_check_settings import PREMISES, LinearCheckError, LinearCheckSettings
from .linear_plant import grid_points_per_axis, model_at

__all__ = ["CheckLayout", "PremiseCounts", "ChunkCounts", "run_chunk"]


class CheckLayout(NamedTuple):
    """How both loops' counts sit side by side: steps, and each loop's columns."""

    #: closed-loop steps K (the settings' steps, or the horizon)
    closed_steps: int
    #: the design's horizon T (prediction steps)
    horizon: int
    #: grid points per uncertainty axis of the interpolant
    grid_points: int
    #: cumulative state counts: loop i's states are columns offsets[i] .. offsets[i + 1] - 1
    state_offsets: np.ndarray
    #: cumulative input counts, likewise
    input_offsets: np.ndarray

    @classmethod
    def of(cls, loops: tuple, cfg: LinearCheckSettings) -> CheckLayout:
        return cls(closed_steps=cfg.steps or loops[0].horizon_steps,
                   horizon=loops[0].horizon_steps, grid_points=grid_points_per_axis(loops[0]),
                   state_offsets=np.cumsum([0] + [lp.n for lp in loops]),
                   input_offsets=np.cumsum([0] + [lp.m for lp in loops]))


@dataclass(frozen=True)
class PremiseCounts:
    """One premise's counts over some runs (the arrays are filled in place).

    Attributes
    ----------
    closed : ndarray (K, n_total)
        Runs with ``|dx_j| > box_j`` per closed-loop step and state.
    prediction : ndarray (T, n_total)
        Likewise along the first QP's open-loop prediction.
    prediction_inputs : ndarray (T, m_total)
        Runs whose predicted input leaves its limits, per step and input.
    closed_max_ratio, prediction_max_ratio : ndarray (n_total,)
        The largest ``|dx_j| / box_j`` seen.
    closed_after_fallback : ndarray (n_total,)
        Closed-loop violations at or after a step the hard QP did not serve.
    infeasible : ndarray (loops, K)
        Runs whose hard QP was not solved, per loop and step.
    runs_with_infeasible : ndarray (loops,)
    status : tuple of Counter
        The QP status texts per loop.
    """

    closed: np.ndarray
    prediction: np.ndarray
    prediction_inputs: np.ndarray
    closed_max_ratio: np.ndarray
    prediction_max_ratio: np.ndarray
    closed_after_fallback: np.ndarray
    infeasible: np.ndarray
    runs_with_infeasible: np.ndarray
    status: tuple

    @classmethod
    def zeros(cls, layout: CheckLayout) -> PremiseCounts:
        K, T = layout.closed_steps, layout.horizon
        n_tot, m_tot = layout.state_offsets[-1], layout.input_offsets[-1]
        loops = len(layout.state_offsets) - 1
        return cls(closed=np.zeros((K, n_tot), int), prediction=np.zeros((T, n_tot), int),
                   prediction_inputs=np.zeros((T, m_tot), int),
                   closed_max_ratio=np.zeros(n_tot), prediction_max_ratio=np.zeros(n_tot),
                   closed_after_fallback=np.zeros(n_tot, int),
                   infeasible=np.zeros((loops, K), int),
                   runs_with_infeasible=np.zeros(loops, int),
                   status=tuple(Counter() for _ in range(loops)))

    def merged(self, other: PremiseCounts) -> PremiseCounts:
        """The counts of both sets of runs (maxima for the ratios, sums otherwise)."""
        values = {}
        for f in fields(self):
            mine, theirs = getattr(self, f.name), getattr(other, f.name)
            if f.name == "status":
                values[f.name] = tuple(Counter(a) + Counter(b) for a, b in zip(mine, theirs))
            elif f.name.endswith("max_ratio"):  # a maximum, not a count
                values[f.name] = np.maximum(mine, theirs)
            else:
                values[f.name] = mine + theirs
        return PremiseCounts(**values)


class ChunkCounts(NamedTuple):
    """Counts of a chunk of runs: per premise (:data:`PREMISES`), and the start-state draws
    per loop."""

    premises: dict
    start_draws: np.ndarray

    def merged(self, other: ChunkCounts) -> ChunkCounts:
        return ChunkCounts(premises={p: c.merged(other.premises[p])
                                     for p, c in self.premises.items()},
                           start_draws=self.start_draws + other.start_draws)


class _Slot(NamedTuple):
    """Where loop ``index`` writes: its state columns and its input columns."""

    index: int
    cols: slice
    in_cols: slice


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


def _draw_run(loops: tuple, ctls: list, cfg: LinearCheckSettings, child, steps: int,
              start_draws: np.ndarray):
    """One run's draws from its seed ``child``: per loop ``(dx0, v*(dx0))``, the q sequence
    ``s`` (steps, 3) and per loop the noise sequence (steps, n); ``start_draws`` counted."""
    rng_start, rng_q, rng_w = (np.random.default_rng(c) for c in child.spawn(3))
    starts = []
    for i, ctl in enumerate(ctls):
        dx0, sol0, draws = _feasible_start(ctl, rng_start, cfg.start_fraction,
                                           cfg.max_start_draws)
        starts.append((dx0, sol0.v))
        start_draws[i] += draws
    s_steps = rng_q.uniform(-1.0, 1.0, (steps, 3))
    w_steps = [rng_w.uniform(-1.0, 1.0, (steps, lp.n)) * np.asarray(
        lp.info["noise_halfwidth_used"], float) for lp in loops]
    return starts, s_steps, w_steps


def _fly_prediction(loop, models: list, start: tuple, w: np.ndarray, counts: PremiseCounts,
                    slot: _Slot) -> None:
    """The policy u_l = K dx_l + v*_l of the QP at dx0, flown open loop for T steps."""
    dx0, v0 = start
    cols, box = slot.cols, loop.state_box
    u_lo, u_hi = loop.u_min - loop.u_trim, loop.u_max - loop.u_trim
    dx = dx0.copy()
    for ell in range(counts.prediction.shape[0]):
        du = loop.K @ dx + v0[ell * loop.m:(ell + 1) * loop.m]
        counts.prediction_inputs[ell, slot.in_cols] += ((du < u_lo) | (du > u_hi))
        A, B = models[ell]
        dx = A @ dx + B @ du + w[ell]
        ratio = np.abs(dx) / box
        counts.prediction[ell, cols] += ratio > 1.0
        np.maximum(counts.prediction_max_ratio[cols], ratio,
                   out=counts.prediction_max_ratio[cols])


def _fly_closed_loop(ctl: LoopController, models: list, dx0: np.ndarray, w: np.ndarray,
                     counts: PremiseCounts, slot: _Slot) -> None:
    """The paper's step (hard QP, else K dx) at every closed-loop step from dx0."""
    loop, i, cols = ctl.loop, slot.index, slot.cols
    box = loop.state_box
    dx = dx0.copy()
    any_infeasible = False
    for k in range(counts.closed.shape[0]):
        u, rec = ctl.regulate(loop.x_trim + dx, loop.x_trim)
        counts.status[i][rec.status] += 1
        if rec.fallback:
            counts.infeasible[i, k] += 1
            any_infeasible = True
        A, B = models[k]
        dx = A @ dx + B @ (u - loop.u_trim) + w[k]
        ratio = np.abs(dx) / box
        counts.closed[k, cols] += ratio > 1.0
        if any_infeasible:
            counts.closed_after_fallback[cols] += ratio > 1.0
        np.maximum(counts.closed_max_ratio[cols], ratio, out=counts.closed_max_ratio[cols])
    counts.runs_with_infeasible[i] += any_infeasible


def run_chunk(loops: tuple, cfg: LinearCheckSettings, first: int, count: int) -> ChunkCounts:
    """Fly runs ``first .. first + count - 1`` of both premises (see
    :func:`~smpc_autopilot.validation.linear_check.linear_monte_carlo`) and return their
    counts (picklable, for a worker process)."""
    layout = CheckLayout.of(loops, cfg)
    steps = max(layout.closed_steps, layout.horizon)
    g = layout.grid_points
    offsets, in_off = layout.state_offsets, layout.input_offsets
    out = {p: PremiseCounts.zeros(layout) for p in PREMISES}
    start_draws = np.zeros(len(loops), int)
    children = np.random.SeedSequence(cfg.seed).spawn(first + count)[first:]
    for child in children:
        # fresh solvers per run: a solve depends on the solver's history only within the run,
        # so a run gives the same numbers in any chunk (any number of workers)
        ctls = [LoopController(loop, cfg.backend, soft_fallback=False) for loop in loops]
        starts, s_steps, w_steps = _draw_run(loops, ctls, cfg, child, steps, start_draws)
        for premise, counts in out.items():
            for i, (ctl, loop) in enumerate(zip(ctls, loops)):
                if premise == "iid":
                    models = [model_at(loop, s, g) for s in s_steps]
                else:
                    models = [model_at(loop, s_steps[0], g)] * steps
                slot = _Slot(i, slice(offsets[i], offsets[i + 1]),
                             slice(in_off[i], in_off[i + 1]))
                _fly_prediction(loop, models, starts[i], w_steps[i], counts, slot)
                _fly_closed_loop(ctl, models, starts[i][0], w_steps[i], counts, slot)
    return ChunkCounts(premises=out, start_draws=start_draws)
