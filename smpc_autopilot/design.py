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

The result is stored in ``<cache_dir>/<sha256>.npz``, keyed by a hash of every setting, of the
source of this package's offline modules and of the aircraft (the linear-model provider's
``fingerprint``, or the linear models themselves); the same settings load it back. The
default ``cache_dir`` is a per-user folder (:func:`default_cache_dir`), not the working
directory, so that a campaign started from any folder, or a Dask worker, finds it.
"""

from __future__ import annotations

import hashlib
import json
import os
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .cost import expected_cost_matrix, expected_lyapunov, lyapunov_residuals
from .gain import robust_gain
from .reduction import EmptySetError, compress, partition_cells, remove_redundant
from .sampling import draw_samples, sample_count
from .settings import SMPCSettings
from .tightening import (ConstraintSpec, first_step_input_rows, first_step_robust_rows,
                         sampled_groups)
from .uncertainty import UncertainModel, build_uncertain_models, interpolation_error
from .trim_schedule import TrimSchedule, trim_schedule_from_provider

__all__ = ["LoopDesign", "SMPCDesign", "design_smpc", "design_loop", "default_models_provider",
           "loop_limits"]

def default_cache_dir() -> Path:
    """The per-user design cache: ``$MH850_CACHE_DIR`` if set, else
    ``$XDG_CACHE_HOME/mh850/smpc``, else ``~/.cache/mh850/smpc``."""
    explicit = os.environ.get("MH850_CACHE_DIR")
    if explicit:
        return Path(explicit)
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "mh850" / "smpc"


_OFFLINE_MODULES = ("settings.py", "uncertainty.py", "gain.py", "cost.py", "sampling.py",
                    "tightening.py", "reduction.py", "design.py", "trim_schedule.py")
_ARRAYS = ("K", "P", "P_expected", "S", "G_v", "G_t", "G_x", "G_ax", "h", "v_lo", "v_hi",
           "dx_domain", "x_trim", "u_trim", "u_min", "u_max", "state_box", "spectral_radii",
           "A_grid", "B_grid", "lyap_vertex_max", "G_u")


@dataclass(frozen=True)
class LoopDesign:
    """Offline design of one loop (deviation coordinates, SI).

    Attributes
    ----------
    name : str
    states, inputs : tuple of str
    dt_s : float
    horizon_steps : int
    x_trim, u_trim : ndarray
        Nominal trim (absolute); dx = x - r with r the trim carrying the references.
    u_min, u_max : ndarray
        Absolute input limits (saturation).
    state_box : ndarray
        Half-widths of the state-deviation box.
    K, P, P_expected, S : ndarray
        Robust gain, robust terminal weight (used), expected-Lyapunov solution (reported),
        expected-cost matrix of z = [dx; v].
    G_v, G_t, G_x, G_ax, h : ndarray
        Online constraint rows (module docstring).
    v_lo, v_hi, dx_domain : ndarray
    spectral_radii : ndarray
        rho(A_g + B_g K) at every grid model.
    A_grid, B_grid : ndarray
        The grid models (for simulation and checks).
    lyap_vertex_max : ndarray
        max eig(Q + K'RK + A_cl,g' P A_cl,g - P) per grid model (<= 0).
    info : dict
        Counts, times, samples, feasibility; JSON-serializable.
    G_u : ndarray (rows, m)
        Each row's sign on each input's limit (+1 upper, -1 lower, 0 a state row): a trim
        offset du_trim moves the right-hand side by ``- G_u du_trim``.
    """

    name: str
    states: tuple
    inputs: tuple
    dt_s: float
    horizon_steps: int
    x_trim: np.ndarray
    u_trim: np.ndarray
    u_min: np.ndarray
    u_max: np.ndarray
    state_box: np.ndarray
    K: np.ndarray
    P: np.ndarray
    P_expected: np.ndarray
    S: np.ndarray
    G_v: np.ndarray
    G_t: np.ndarray
    G_x: np.ndarray
    G_ax: np.ndarray
    h: np.ndarray
    v_lo: np.ndarray
    v_hi: np.ndarray
    dx_domain: np.ndarray
    spectral_radii: np.ndarray
    A_grid: np.ndarray
    B_grid: np.ndarray
    lyap_vertex_max: np.ndarray
    info: dict = field(default_factory=dict)
    G_u: np.ndarray | None = None

    @property
    def n(self) -> int:
        return len(self.states)

    @property
    def m(self) -> int:
        return len(self.inputs)

    @property
    def spectral_radius_max(self) -> float:
        return float(np.max(self.spectral_radii))

    def rhs(self, dx: np.ndarray, du_trim: np.ndarray | None = None) -> np.ndarray:
        """h - G_x dx - G_ax |dx| (- G_u du_trim with a scheduled trim offset)."""
        r = self.h - self.G_x @ dx - self.G_ax @ np.abs(dx)
        return r if du_trim is None else r - self.G_u @ du_trim

    def summary(self) -> dict:
        """The CLI's per-loop record."""
        return {
            "samples_per_constraint": self.info["samples_per_constraint"],
            "constraints_sampled": self.info["constraints_sampled"],
            "constraints_after_reduction": self.info["constraints_after_reduction"],
            "design_time_s": self.info["design_time_s"],
            "K": self.K.tolist(),
            "spectral_radius_max": self.spectral_radius_max,
            "feasible_at_trim": self.info["feasible_at_trim"],
            "feasible_share_quarter_box": self.info.get("feasible_share_quarter_box"),
            "recursive_feasibility_certified": self.info.get("recursive_feasibility_certified"),
            "reduction_method": self.info["reduction_method"],
            "compress_cells": self.info.get("compress_cells"),
            "counts_by_kind": self.info["counts_by_kind"],
        }


@dataclass(frozen=True)
class SMPCDesign:
    """Both loops' designs plus where they came from."""

    settings: SMPCSettings
    longitudinal: LoopDesign
    lateral: LoopDesign
    cache_path: Path
    cache_hit: bool
    key: str
    info: dict = field(default_factory=dict)
    trim_schedule: TrimSchedule | None = None

    @property
    def period_s(self) -> float:
        return self.settings.dt_s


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


def _source_hash() -> str:
    h = hashlib.sha256()
    here = Path(__file__).resolve().parent
    for name in _OFFLINE_MODULES:
        h.update(name.encode())
        h.update((here / name).read_bytes())
    return h.hexdigest()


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
def loop_limits(settings: SMPCSettings, name: str):
    """(Q, R, state_box, noise, u_min, u_max) of a loop, absolute input limits."""
    if name == "longitudinal":
        return (np.diag(settings.q_long_diag), np.diag(settings.r_long_diag),
                np.array(settings.state_box_long_si), np.array(settings.noise_long_halfwidth_si),
                np.array([settings.throttle_min, -settings.elevator_limit]),
                np.array([settings.throttle_max, settings.elevator_limit]))
    return (np.diag(settings.q_lat_diag), np.diag(settings.r_lat_diag),
            np.array(settings.state_box_lat_si), np.array(settings.noise_lat_halfwidth_si),
            np.array([-settings.aileron_limit]), np.array([settings.aileron_limit]))


def _qp_feasible(G_v, G_t, rhs, v_lo, v_hi) -> bool:
    from scipy.optimize import linprog

    nv = G_v.shape[1]
    A = np.vstack([np.hstack([G_v, G_t]),
                   np.hstack([np.eye(nv), -np.eye(nv)]),
                   np.hstack([-np.eye(nv), -np.eye(nv)])])
    b = np.concatenate([rhs, np.zeros(2 * nv)])
    bounds = [(lo, hi) for lo, hi in zip(v_lo, v_hi)] + [(0, None)] * nv
    res = linprog(np.zeros(2 * nv), A_ub=A, b_ub=b, bounds=bounds, method="highs")
    return bool(res.status == 0)


#: Deviations drawn for :func:`feasible_share`.
FEASIBLE_SHARE_DRAWS = 200


def feasible_share(G_v, G_t, G_x, G_ax, h, v_lo, v_hi, box, fraction: float,
                   rng: np.random.Generator, draws: int = FEASIBLE_SHARE_DRAWS) -> float:
    """Share of dx drawn uniformly in ``fraction * box`` for which the QP is feasible (LP)."""
    ok = 0
    for _ in range(draws):
        dx = rng.uniform(-1.0, 1.0, len(box)) * fraction * box
        ok += _qp_feasible(G_v, G_t, h - G_x @ dx - G_ax @ np.abs(dx), v_lo, v_hi)
    return ok / draws


def _box_corners(half: np.ndarray):
    n = len(half)
    for k in range(2 ** n):
        signs = np.array([1.0 if (k >> i) & 1 else -1.0 for i in range(n)])
        yield signs * half


def certify_first_step_set(all_feasible, c_min: float, c_max: float, iters: int = 8
                           ) -> tuple[float, bool]:
    """Largest scale c in (c_min, c_max] (bisection) with the QP, including D_R into
    C = {|dx| <= c box}, feasible at every corner of C. The QP's feasible set of dx is convex,
    so then C lies inside it: every feasible step lands in C (D_R) where the QP is feasible
    again, which certifies recursive feasibility. Returns (c, certified)."""
    if all_feasible(c_max):
        return c_max, True
    lo, hi = c_min, c_max
    best = None
    for _ in range(iters):
        mid = 0.5 * (lo + hi)
        if mid > c_min and all_feasible(mid):
            best, lo = mid, mid
        else:
            hi = mid
    if best is None:
        return c_max, False
    return best, True


def _final_reduction(G_x, G_ax, G_v, G_t, h, dx_domain, v_box, protect) -> np.ndarray:
    """Exact redundancy removal of the QP's own rows, in the lifted variables
    (dx, s, v, t) with s >= |dx| and t >= |v| as fixed rows; dx within the domain. A row is
    dropped only if the others imply it there, so the feasible set does not change.
    Returns the indices kept (``protect`` rows always kept)."""
    n, nv = G_x.shape[1], G_v.shape[1]
    A = np.hstack([G_x, G_ax, G_v, G_t])
    In, Iv = np.eye(n), np.eye(nv)
    Zn, Zv, Znv = np.zeros((n, n)), np.zeros((nv, nv)), np.zeros((n, nv))
    fixed_A = np.vstack([
        np.hstack([In, -In, Znv, Znv]), np.hstack([-In, -In, Znv, Znv]),
        np.hstack([Znv.T, Znv.T, Iv, -Iv]), np.hstack([Znv.T, Znv.T, -Iv, -Iv])])
    fixed_b = np.zeros(2 * n + 2 * nv)
    lo = np.concatenate([-dx_domain, np.zeros(n), -v_box, np.zeros(nv)])
    hi = np.concatenate([dx_domain, dx_domain, v_box, v_box])
    cand = np.flatnonzero(~protect)
    try:
        keep = remove_redundant(A[cand], h[cand], lo, hi,
                                fixed=(np.vstack([fixed_A, A[protect]]),
                                       np.concatenate([fixed_b, h[protect]])))
    except EmptySetError:
        return np.arange(len(h))
    return np.sort(np.concatenate([np.flatnonzero(protect), cand[keep]]))


def design_loop(model: UncertainModel, settings: SMPCSettings, rng: np.random.Generator
                ) -> LoopDesign:
    """Offline design of one loop; see the module docstring."""
    t0 = time.perf_counter()
    T = settings.horizon_steps
    n, m = model.n, model.m
    Q, R, box, noise, u_min, u_max = loop_limits(settings, model.name)
    noise = noise * settings.noise_scale
    u_lo, u_hi = u_min - model.u_trim, u_max - model.u_trim
    if np.any(u_lo >= 0) or np.any(u_hi <= 0):
        raise ValueError(f"{model.name}: trim input {model.u_trim} is not strictly inside the "
                         f"input limits [{u_min}, {u_max}]")
    u_bound = settings.gain_input_bound_fraction * np.minimum(-u_lo, u_hi) \
        if settings.gain_input_bound_fraction > 0 else None
    gain = robust_gain(model.A_grid, model.B_grid, Q, R, box, u_hi - u_lo, u_bound=u_bound)
    K = gain.K
    Acl = model.A_grid + np.einsum("gij,jk->gik", model.B_grid, K)
    M = model.gram()
    Qbar = Q + K.T @ R @ K
    P = gain.P
    P_exp = expected_lyapunov(Acl, M, Qbar)
    lyap_vert, _ = lyapunov_residuals(Acl, M, Qbar, P)
    S = expected_cost_matrix(model.A_grid, model.B_grid, M, K, Q, R, P, T)
    t_cost = time.perf_counter()

    Nsamp = settings.sample_count_override or sample_count(T * m, settings.epsilon, settings.delta)
    spec = ConstraintSpec(state_box=box, u_lo=u_lo, u_hi=u_hi, noise=noise)
    samples = draw_samples(rng, Nsamp, T, noise)
    v_box = np.tile(settings.v_box_fraction * (u_hi - u_lo), T)
    dx_domain = settings.domain_box_factor * box
    zlo = np.concatenate([-dx_domain, -v_box])
    zhi = np.concatenate([dx_domain, v_box])
    rows_v, rows_t, rows_x, rows_ax, rhs, kinds, rows_u = [], [], [], [], [], [], []
    counts: dict[str, dict[str, int]] = {}
    n_sampled = 0
    empty_groups = 0

    def add(kind, a, bval, ax=None, at=None, gu=None):
        rows_u.append(np.zeros(m) if gu is None else gu)
        rows_x.append(a[:n])
        rows_v.append(a[n:])
        rows_ax.append(np.zeros(n) if ax is None else ax)
        rows_t.append(np.zeros(T * m) if at is None else at)
        rhs.append(bval)
        kinds.append(kind)

    zscale = np.concatenate([box, v_box])
    for grp in sampled_groups(model, K, samples, spec, T):
        key = grp.kind
        c = counts.setdefault(key, {"before": 0, "after": 0})
        cells = (partition_cells(grp.normals, zscale, settings.compress_cells)
                 if settings.reduction_method == "compress" else None)
        for side, (A, b) in zip((1.0, -1.0), grp.one_sided()):
            c["before"] += len(b)
            n_sampled += len(b)
            gu = input_sign_row(grp.kind, grp.index, side, m)
            if cells is not None:
                for idx in cells:
                    row = compress(A[idx], b[idx], n)
                    add(key, row.a, row.beta, ax=row.dabs_x, at=row.dabs_v, gu=gu)
                    c["after"] += 1
            else:
                # rows at step l involve v_0 .. v_l (input rows carry v_l itself)
                d_eff = n + min(grp.step + 1, T) * m
                try:
                    keep = remove_redundant(A[:, :d_eff], b, zlo[:d_eff], zhi[:d_eff])
                except EmptySetError:
                    # an empty sampled set stays empty: never replaced by a larger one
                    raise ValueError(f"{model.name}: the sampled set of {key} rows at step "
                                     f"{grp.step} is empty in the design domain (noise too "
                                     "large for the state box)") from None
                for i in keep:
                    add(key, A[i], float(b[i]), gu=gu)
                c["after"] += len(keep)
    t_samp = time.perf_counter()

    # exact first-step input rows
    A0, b0 = first_step_input_rows(K, spec, T)
    counts["first_step_input"] = {"before": len(b0), "after": len(b0)}
    for a, bval, gu in zip(A0, b0, np.vstack([np.eye(m), -np.eye(m)])):
        add("first_step_input", a, float(bval), gu=gu)
    # first-step robust set D_R into a box C on which the whole QP is feasible
    G_v0, G_t0 = np.array(rows_v), np.array(rows_t)
    G_x0, G_ax0, h0 = np.array(rows_x), np.array(rows_ax), np.array(rhs)
    c_min = float(np.max(noise / box)) if np.any(noise > 0) else 0.0

    def dr_rows(scale):
        AR, bR = first_step_robust_rows(model, K, spec, T, scale=scale)
        return AR, bR

    def all_feasible(scale):
        AR, bR = dr_rows(scale)
        Gv = np.vstack([G_v0, AR[:, n:]])
        Gt = np.vstack([G_t0, np.zeros((len(bR), T * m))])
        for corner in _box_corners(scale * box):
            r = np.concatenate([h0 - G_x0 @ corner - G_ax0 @ np.abs(corner),
                                bR - AR[:, :n] @ corner])
            if not _qp_feasible(Gv, Gt, r, -v_box, v_box):
                return False
        return True

    scale, certified = certify_first_step_set(all_feasible, c_min, settings.first_step_set_max)
    AR, bR = dr_rows(scale)
    d_eff = n + m
    try:
        keepR = remove_redundant(AR[:, :d_eff], bR, zlo[:d_eff], zhi[:d_eff])
    except EmptySetError:
        keepR = np.arange(len(bR))
        empty_groups += 1
    counts["first_step_robust"] = {"before": len(bR), "after": len(keepR)}
    for i in keepR:
        add("first_step_robust", AR[i], float(bR[i]))
    n_sampled += len(b0) + len(bR)

    G_v, G_t = np.array(rows_v), np.array(rows_t)
    G_x, G_ax, h = np.array(rows_x), np.array(rows_ax), np.array(rhs)
    G_u = np.array(rows_u)
    kinds_arr = np.array(kinds)
    rows_before_final = len(h)
    if settings.final_redundancy_removal:
        keep = _final_reduction(G_x, G_ax, G_v, G_t, h, dx_domain, v_box,
                                protect=kinds_arr == "first_step_input")
        G_v, G_t, G_x, G_ax, h = G_v[keep], G_t[keep], G_x[keep], G_ax[keep], h[keep]
        G_u = G_u[keep]
        kinds_arr = kinds_arr[keep]
        for key in counts:
            counts[key]["after"] = int(np.sum(kinds_arr == key))
    kinds = kinds_arr.tolist()
    feasible = _qp_feasible(G_v, G_t, h, -v_box, v_box)
    t_end = time.perf_counter()
    share = feasible_share(G_v, G_t, G_x, G_ax, h, -v_box, v_box, box, 0.25,
                           np.random.default_rng(settings.seed))
    info = {
        "samples_per_constraint": int(Nsamp),
        "samples_from_bound": settings.sample_count_override == 0,
        "zeta": int(T * m),
        "constraints_sampled": int(n_sampled),
        "constraints_after_reduction": int(len(h)),
        "counts_by_kind": counts,
        "reduction_method": settings.reduction_method,
        "compress_cells": settings.compress_cells,
        "empty_groups": int(empty_groups),
        "feasible_at_trim": feasible,
        "feasible_share_quarter_box": share,
        "design_time_s": float(t_end - t0),
        "time_gain_cost_s": float(t_cost - t0),
        "time_sampling_reduction_s": float(t_samp - t_cost),
        "lmi_gamma": gain.gamma,
        "lmi_status": gain.solver_status,
        "noise_halfwidth_used": noise.tolist(),
        "rows_before_final_reduction": int(rows_before_final),
        "first_step_set_scale": float(scale),
        "recursive_feasibility_certified": bool(certified),
        "P_minus_P_expected_min_eig": float(np.min(np.linalg.eigvalsh(P - P_exp))),
        "row_kinds": kinds,
    }
    return LoopDesign(
        name=model.name, states=model.states, inputs=model.inputs, dt_s=model.dt_s,
        horizon_steps=T, x_trim=model.x_trim, u_trim=model.u_trim, u_min=u_min, u_max=u_max,
        state_box=box, K=K, P=P, P_expected=P_exp, S=S, G_v=G_v, G_t=G_t, G_x=G_x, G_ax=G_ax,
        h=h, v_lo=-v_box, v_hi=v_box, dx_domain=dx_domain, spectral_radii=gain.spectral_radii,
        A_grid=model.A_grid, B_grid=model.B_grid, lyap_vertex_max=lyap_vert, info=info, G_u=G_u)


def input_sign_row(kind: str, index: int, side: float, m: int) -> np.ndarray:
    """The ``G_u`` row of a sampled row: ``side`` on input ``index`` for input rows."""
    gu = np.zeros(m)
    if kind in ("input", "terminal_input"):
        gu[index] = side
    return gu


# ---------------------------------------------------------------------------- cache
def _save(path: Path, design: SMPCDesign) -> None:
    arrays = {}
    meta = {"key": design.key, "settings": design.settings.to_dict(), "info": design.info}
    for loop in (design.longitudinal, design.lateral):
        for name in _ARRAYS:
            arrays[f"{loop.name}.{name}"] = np.asarray(getattr(loop, name))
        meta[loop.name] = {"states": list(loop.states), "inputs": list(loop.inputs),
                           "dt_s": loop.dt_s, "horizon_steps": loop.horizon_steps,
                           "info": loop.info}
    if design.trim_schedule is not None:
        arrays["trim_schedule.airspeed_mps"] = design.trim_schedule.airspeed_mps
        arrays["trim_schedule.x_long"] = design.trim_schedule.x_long
        arrays["trim_schedule.u_long"] = design.trim_schedule.u_long
    arrays["meta"] = np.array(json.dumps(meta))
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, suffix=".tmp.npz")
    os.close(fd)
    try:
        np.savez(tmp, **arrays)
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def _load(path: Path, settings: SMPCSettings, key: str) -> SMPCDesign:
    with np.load(path, allow_pickle=False) as data:
        meta = json.loads(str(data["meta"]))
        loops = []
        for name in ("longitudinal", "lateral"):
            lm = meta[name]
            kw = {a: data[f"{name}.{a}"] for a in _ARRAYS}
            loops.append(LoopDesign(name=name, states=tuple(lm["states"]),
                                    inputs=tuple(lm["inputs"]), dt_s=lm["dt_s"],
                                    horizon_steps=lm["horizon_steps"], info=lm["info"], **kw))
        schedule = None
        if "trim_schedule.airspeed_mps" in data:
            schedule = TrimSchedule(data["trim_schedule.airspeed_mps"],
                                    data["trim_schedule.x_long"], data["trim_schedule.u_long"])
    return SMPCDesign(settings=settings, longitudinal=loops[0], lateral=loops[1],
                      cache_path=path, cache_hit=True, key=key, info=meta["info"],
                      trim_schedule=schedule)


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
    key_src = json.dumps({"settings": settings.to_dict(), "models": fp, "code": _source_hash()},
                         sort_keys=True)
    key = hashlib.sha256(key_src.encode()).hexdigest()[:24]
    path = Path(cache_dir if cache_dir is not None else default_cache_dir()) / f"{key}.npz"
    if use_cache and path.exists():
        return _load(path, settings, key)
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
    info = {"linearization_time_s": t_lin, "interpolation_check_time_s": t_interp,
            "interpolation_error": interp, "models_fingerprint": fp,
            "grid_models": int(models[0].A_grid.shape[0]),
            "trim_schedule_time_s": time.perf_counter() - t2}
    design = SMPCDesign(settings=settings, longitudinal=long, lateral=lat, cache_path=path,
                        cache_hit=False, key=key, info=info, trim_schedule=schedule)
    _save(path, design)
    return design
