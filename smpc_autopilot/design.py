"""The offline step of the sample-based SMPC, for both loops, cached on disk.

``design = design_smpc(settings)`` linearizes the aircraft on the uncertainty grid, designs
the robust gain K (vertex LMI), the terminal weight P and the expected-cost matrix S, draws
Ntilde(T m, epsilon, delta) samples of (q, w), builds the sampled tightened constraints of
states, inputs and terminal set plus the first-step robust set D_R, and reduces them
(:mod:`smpc_autopilot.reduction`). The online QP of a loop, in v with dx fixed, is

    min_v  z' S z,  z = [dx; v]
    s.t.   G_v v + G_t t <= h - G_x dx - G_ax |dx|,   -t <= v <= t,   v_lo <= v <= v_hi,

(t is the auxiliary bound of |v| used by the compression; for the exact method G_t = 0)
and is valid while |dx| <= dx_domain (outside it the autopilot uses its fallback).

The result (:class:`~smpc_autopilot.loop_design.SMPCDesign`) is stored in
``<cache_dir>/<sha256>.npz`` (:mod:`smpc_autopilot.design_cache`), keyed by a hash of every
setting, of the source of this package's offline modules and of the aircraft (the
linear-model provider's ``fingerprint``, or the linear models themselves); the same settings
load it back. The default ``cache_dir`` is a per-user folder (:func:`default_cache_dir`), not
the working directory, so that a campaign started from any folder, or a Dask worker, finds
it.
"""

from __future__ import annotations

import hashlib
import json
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .blocking import block_smpc_design
from .constraint_rows import (ConstraintRows, RowTally, add_first_step_rows, add_sampled_rows,
                              final_rows, input_sign_row)
from .cost import expected_cost_matrix, expected_lyapunov, lyapunov_residuals
from .design_cache import default_cache_dir, load_design, save_design, source_hash
from .feasibility import (FEASIBLE_SHARE_DRAWS, certify_first_step_set, feasible_share,
                          qp_feasible)
from .gain import RobustGain, robust_gain
from .loop_design import DesignInfo, LoopDesign, LoopDesignInfo, SMPCDesign
from .loop_problem import LoopProblem, loop_limits, loop_problem
from .sampling import draw_samples, sample_count
from .settings import SMPCSettings
from .trim_schedule import trim_schedule_from_provider
from .uncertainty import UncertainModel, build_uncertain_models, interpolation_error

__all__ = ["LoopDesign", "LoopDesignInfo", "SMPCDesign", "DesignInfo", "design_smpc",
           "design_loop", "default_models_provider", "loop_limits", "default_cache_dir",
           "GainAndCost", "gain_and_cost", "feasible_share", "FEASIBLE_SHARE_DRAWS",
           "certify_first_step_set", "input_sign_row"]


# ---------------------------------------------------------------------------- model provider
def default_models_provider():
    """``aircraft.linear_models.linearize`` with a fingerprint of the aircraft's sources."""
    import aircraft
    from aircraft.linear_models import linearize  # lands from the aircraft package

    root = Path(aircraft.__file__).resolve().parent
    h = hashlib.sha256()
    for path in sorted(list(root.glob("*.py")) + list(root.glob("MH850/**/*.xml"))):
        h.update(path.relative_to(root).as_posix().encode())
        h.update(path.read_bytes())

    def provider(mass_scale=1.0, speed_scale=1.0, inertia_scale=1.0, dt_s=0.1):
        return linearize(mass_scale=mass_scale, speed_scale=speed_scale,
                         inertia_scale=inertia_scale, dt_s=dt_s)

    provider.fingerprint = "aircraft:" + h.hexdigest()
    return provider


def _models_fingerprint(provider, settings: SMPCSettings) -> tuple[str, tuple | None]:
    fp = getattr(provider, "fingerprint", None)
    if fp:
        return str(fp), None
    # no fingerprint: the linear models themselves are the key
    models = build_uncertain_models(provider, settings.uncertainty_fraction,
                                    settings.grid_points_per_axis, settings.dt_s)
    h = hashlib.sha256()
    for mdl in models:
        for arr in (mdl.A_grid, mdl.B_grid, mdl.x_trim, mdl.u_trim):
            h.update(np.ascontiguousarray(arr, dtype=float).tobytes())
    return "models:" + h.hexdigest(), models


# ---------------------------------------------------------------------------- one loop
@dataclass(frozen=True)
class GainAndCost:
    """The robust gain and the cost of a loop (:func:`gain_and_cost`): ``gain`` (K, P),
    ``P_expected`` the expected-Lyapunov solution, ``lyap_vertex_max`` the robust Lyapunov
    residual per grid model, ``S`` the expected-cost matrix of z = [dx; v]."""

    gain: RobustGain
    P_expected: np.ndarray
    lyap_vertex_max: np.ndarray
    S: np.ndarray


def gain_and_cost(model: UncertainModel, problem: LoopProblem, settings: SMPCSettings
                  ) -> GainAndCost:
    """The vertex-LMI gain K with its P, and the expected cost S over the horizon."""
    Q, R, u_lo, u_hi = problem.Q, problem.R, problem.u_lo, problem.u_hi
    u_bound = settings.gain_input_bound_fraction * np.minimum(-u_lo, u_hi) \
        if settings.gain_input_bound_fraction > 0 else None
    gain = robust_gain(model.A_grid, model.B_grid, Q, R, problem.box, u_hi - u_lo,
                       u_bound=u_bound)
    K = gain.K
    Acl = model.A_grid + np.einsum("gij,jk->gik", model.B_grid, K)
    M = model.gram()
    Qbar = Q + K.T @ R @ K
    P = gain.P
    P_exp = expected_lyapunov(Acl, M, Qbar)
    lyap_vert, _ = lyapunov_residuals(Acl, M, Qbar, P)
    S = expected_cost_matrix(model.A_grid, model.B_grid, M, K, Q, R, P, problem.horizon_steps)
    return GainAndCost(gain=gain, P_expected=P_exp, lyap_vertex_max=lyap_vert, S=S)


def design_loop(model: UncertainModel, settings: SMPCSettings, rng: np.random.Generator
                ) -> LoopDesign:
    """Offline design of one loop; see the module docstring."""
    t0 = time.perf_counter()
    problem = loop_problem(model, settings)
    T, m = problem.horizon_steps, model.m
    box, v_box, noise = problem.box, problem.v_box, problem.noise
    cost = gain_and_cost(model, problem, settings)
    gain, K, P = cost.gain, cost.gain.K, cost.gain.P
    t_cost = time.perf_counter()

    Nsamp = settings.sample_count_override or sample_count(T * m, settings.epsilon, settings.delta)
    samples = draw_samples(rng, Nsamp, T, noise)
    rows, tally = ConstraintRows(n=model.n, m=m, decisions=T * m), RowTally()
    add_sampled_rows(rows, tally, model, problem, K, samples, settings)
    t_samp = time.perf_counter()
    scale, certified = add_first_step_rows(rows, tally, model, problem, K, settings)
    rows_before_final = len(rows)
    final = final_rows(rows, tally, problem, settings)
    feasible = qp_feasible(final.G_v, final.G_t, final.h, -v_box, v_box)
    t_end = time.perf_counter()
    share = feasible_share(final, -v_box, v_box, box, 0.25,
                           np.random.default_rng(settings.seed))
    info = LoopDesignInfo(
        samples_per_constraint=int(Nsamp),
        samples_from_bound=settings.sample_count_override == 0,
        zeta=int(T * m),
        constraints_sampled=int(tally.sampled),
        constraints_after_reduction=int(len(final.h)),
        counts_by_kind=tally.by_kind,
        reduction_method=settings.reduction_method,
        compress_cells=settings.compress_cells,
        empty_groups=int(tally.empty_groups),
        feasible_at_trim=feasible,
        feasible_share_quarter_box=share,
        design_time_s=float(t_end - t0),
        time_gain_cost_s=float(t_cost - t0),
        time_sampling_reduction_s=float(t_samp - t_cost),
        lmi_gamma=gain.gamma,
        lmi_status=gain.solver_status,
        noise_halfwidth_used=noise.tolist(),
        rows_before_final_reduction=int(rows_before_final),
        first_step_set_scale=float(scale),
        recursive_feasibility_certified=bool(certified),
        P_minus_P_expected_min_eig=float(np.min(np.linalg.eigvalsh(P - cost.P_expected))),
        row_kinds=final.kinds.tolist(),
    )
    return LoopDesign(
        name=model.name, states=model.states, inputs=model.inputs, dt_s=model.dt_s,
        horizon_steps=T, x_trim=model.x_trim, u_trim=model.u_trim, u_min=problem.u_min,
        u_max=problem.u_max, state_box=box, K=K, P=P, P_expected=cost.P_expected, S=cost.S,
        G_v=final.G_v, G_t=final.G_t, G_x=final.G_x, G_ax=final.G_ax, h=final.h,
        v_lo=-v_box, v_hi=v_box, dx_domain=problem.dx_domain,
        spectral_radii=gain.spectral_radii, A_grid=model.A_grid, B_grid=model.B_grid,
        lyap_vertex_max=cost.lyap_vertex_max, info=info, G_u=final.G_u)


# ---------------------------------------------------------------------------- both loops
def design_smpc(settings: SMPCSettings | None = None, models_provider=None,
                cache_dir: str | Path | None = None, use_cache: bool = True
                ) -> SMPCDesign:
    """The whole offline step for both loops (cached); see the module docstring.

    Parameters
    ----------
    settings : SMPCSettings
    models_provider : callable, optional
        ``f(mass_scale=, speed_scale=, inertia_scale=, dt_s=)`` returning linear models with
        ``.longitudinal`` / ``.lateral``; default :func:`default_models_provider` (JSBSim). An
        attribute ``fingerprint`` (str) identifies it in the cache key; without one the
        grid models are computed and hashed.
    cache_dir : path, optional
        Default: :func:`default_cache_dir`.
    use_cache : bool
        False: always recompute (the file is still written).
    """
    settings = settings or SMPCSettings()
    provider = models_provider or default_models_provider()
    fp, models = _models_fingerprint(provider, settings)
    key_src = json.dumps({"settings": settings.to_dict(), "models": fp, "code": source_hash()},
                         sort_keys=True)
    key = hashlib.sha256(key_src.encode()).hexdigest()[:24]
    path = Path(cache_dir if cache_dir is not None else default_cache_dir()) / f"{key}.npz"
    if use_cache and path.exists():
        return load_design(path, settings, key)
    if settings.input_blocks:  # the unblocked design (cached too), then move blocking
        design = block_smpc_design(design_smpc(settings.replace(input_blocks=()), provider,
                                               cache_dir, use_cache), settings, path, key)
        save_design(path, design)
        return design
    t0 = time.perf_counter()
    if models is None:
        models = build_uncertain_models(provider, settings.uncertainty_fraction,
                                        settings.grid_points_per_axis, settings.dt_s)
    t_lin = time.perf_counter() - t0
    seq = np.random.SeedSequence(settings.seed)
    rng_long, rng_lat, rng_check = (np.random.default_rng(s) for s in seq.spawn(3))
    t1 = time.perf_counter()
    interp = interpolation_error(provider, models, settings.interpolation_check_points, rng_check)
    t_interp = time.perf_counter() - t1
    long = design_loop(models[0], settings, rng_long)
    lat = design_loop(models[1], settings, rng_lat)
    t2 = time.perf_counter()
    schedule = trim_schedule_from_provider(provider, settings.dt_s)
    info = DesignInfo(linearization_time_s=t_lin, interpolation_check_time_s=t_interp,
                      interpolation_error=interp, models_fingerprint=fp,
                      grid_models=int(models[0].A_grid.shape[0]),
                      trim_schedule_time_s=time.perf_counter() - t2)
    design = SMPCDesign(settings=settings, longitudinal=long, lateral=lat, cache_path=path,
                        cache_hit=False, key=key, info=info, trim_schedule=schedule)
    save_design(path, design)
    return design
