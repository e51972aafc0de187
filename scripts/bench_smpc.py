"""Benchmarks of the SMPC: offline design time, online QP time (piqp vs DAQP on the same QP
sequence), LQMPC at 0.01 s vs SMPC at 0.1 s compute per simulated second, conservatism of the
reduction, and closed-loop violation / recursive feasibility on the linear models.

``run_benchmarks(...) -> dict`` and ``format_benchmarks(result) -> str``; the project's
``scripts/benchmark.py`` wires them in.
"""

from __future__ import annotations

import time

import numpy as np

from smpc_autopilot.autopilot import AttitudeReference, SMPCAutopilot
from smpc_autopilot.design import design_smpc, loop_limits
from smpc_autopilot.lqmpc import LQMPCAutopilot
from smpc_autopilot.qp import UNCONSTRAINED_OPTIMAL, LoopQP
from smpc_autopilot.reduction import nonredundant_lower_bound
from smpc_autopilot.sampling import draw_samples
from smpc_autopilot.settings import SMPCSettings
from smpc_autopilot.tightening import ConstraintSpec, first_step_input_rows, sampled_groups
from smpc_autopilot.uncertainty import build_uncertain_models
from smpc_autopilot.validation import ClosedLoopSettings, simulate_loop

__all__ = ["run_benchmarks", "format_benchmarks"]


def _stats(t: np.ndarray) -> dict:
    t = np.asarray(t)
    return {"median_ms": float(np.median(t) * 1e3), "p99_ms": float(np.percentile(t, 99) * 1e3),
            "max_ms": float(np.max(t) * 1e3), "count": int(t.size)}


def _replay(loop, dx_seq: np.ndarray) -> dict:
    """Same QP sequence through piqp and DAQP (fresh solvers, set up once each), as the
    autopilot solves it (the unconstrained optimum checked first: ``piqp``, ``daqp``) and
    through the solver alone (``piqp_solver_only``, ``daqp_solver_only``)."""
    out = {}
    sols = {}
    for backend in ("piqp", "daqp"):
        for check in (True, False):
            key = backend if check else f"{backend}_solver_only"
            qp = LoopQP(loop, backend, unconstrained_check=check)
            qp.solve(dx_seq[0])                     # setup outside the timed sequence
            times, cpu, iters, fails, vs, free = [], [], [], 0, [], 0
            for dx in dx_seq:
                c0 = time.thread_time()
                s = qp.solve(dx)
                cpu.append(time.thread_time() - c0)   # not inflated by other processes
                times.append(s.solve_time_s)
                iters.append(s.iterations)
                fails += int(not s.ok)
                free += int(s.status == UNCONSTRAINED_OPTIMAL)
                vs.append(s.v if s.ok else np.full(qp.nv, np.nan))
            cs = _stats(np.array(cpu))
            out[key] = {**_stats(np.array(times)), "iterations_median": float(np.median(iters)),
                        "not_solved": fails, "thread_cpu_median_ms": cs["median_ms"],
                        "thread_cpu_p99_ms": cs["p99_ms"],
                        "unconstrained_optimal_share": free / len(dx_seq)}
            sols[key] = np.array(vs)
    d = np.abs(sols["piqp"] - sols["daqp"])
    out["max_abs_v_difference"] = float(np.nanmax(d)) if np.any(np.isfinite(d)) else None
    # the applied input v_0 at the default tolerance against a tight (1e-11) piqp solve
    tight = LoopQP(loop, "piqp", unconstrained_check=False)
    tight.backend.solver.settings.eps_abs = 1e-11
    tight.backend.solver.settings.eps_rel = 1e-12
    v_tight = np.array([s.v if s.ok else np.full(tight.nv, np.nan)
                        for s in (tight.solve(dx) for dx in dx_seq)])
    d0 = np.abs(sols["piqp"][:, :loop.m] - v_tight[:, :loop.m])
    out["max_abs_v0_difference_to_tight"] = (float(np.nanmax(d0)) if np.any(np.isfinite(d0))
                                             else None)
    for suffix in ("", "_solver_only"):
        p, q = out[f"piqp{suffix}"], out[f"daqp{suffix}"]
        out[f"ratio_piqp_over_daqp_median{suffix}"] = p["median_ms"] / q["median_ms"]
        out[f"ratio_piqp_over_daqp_p99{suffix}"] = p["p99_ms"] / q["p99_ms"]
    return out


def _compute_per_sim_second(ap, models, seconds: float, rng: np.random.Generator) -> dict:
    """Run an autopilot on the nominal linear models (both loops) and time its steps."""
    L, T = models
    dt = ap.period_s
    n_steps = int(round(seconds / dt))
    x, xl = L.x_trim.copy(), T.x_trim.copy()
    x[4] += 0.5
    xl[3] += 0.02
    ref = AttitudeReference(float(L.x_trim[0]), float(L.x_trim[4]), 0.0)
    t_total = 0.0
    fallbacks = 0
    for _ in range(n_steps):
        t0 = time.perf_counter()
        out = ap.step(x, xl, ref)
        t_total += time.perf_counter() - t0
        fallbacks += int(out.longitudinal.fallback) + int(out.lateral.fallback)
        ul = np.array([out.command.throttle, out.command.elevator])
        ut = np.array([out.command.aileron])
        x = L.x_trim + L.A @ (x - L.x_trim) + L.B @ (ul - L.u_trim)
        xl = T.x_trim + T.A @ (xl - T.x_trim) + T.B @ (ut - T.u_trim)
    return {"period_s": dt, "steps": n_steps, "compute_s": t_total,
            "compute_s_per_simulated_s": t_total / seconds, "fallback_loop_steps": fallbacks}


def _conservatism(settings: SMPCSettings, design, provider, samples: int, points: int,
                  rng: np.random.Generator, rays: int, paper_groups: int) -> dict:
    """Feasible-dx fraction of the compressed QP vs the full sampled set (same N), and
    ray-shooting lower bounds of the exact method's non-redundant count at the design's N."""
    from scipy.optimize import linprog

    models = build_uncertain_models(provider, settings.uncertainty_fraction,
                                    settings.grid_points_per_axis, settings.dt_s)
    out = {}
    T = settings.horizon_steps
    for mdl, loop in zip(models, (design.longitudinal, design.lateral)):
        Q, R, box, noise, umin, umax = loop_limits(settings, mdl.name)
        noise = noise * settings.noise_scale
        lo, hi = umin - mdl.u_trim, umax - mdl.u_trim
        K = loop.K
        spec = ConstraintSpec(box, lo, hi, noise)
        n, m = mdl.n, mdl.m
        smp = draw_samples(rng, samples, T, noise)
        FA, Fb = [], []
        for grp in sampled_groups(mdl, K, smp, spec, T):
            for A, b in grp.one_sided():
                FA.append(A)
                Fb.append(b)
        FA, Fb = np.vstack(FA), np.concatenate(Fb)
        A0, b0 = first_step_input_rows(K, spec, T)
        qp = LoopQP(loop, "daqp")
        res = {}
        for scale in (0.1, 0.2, 0.3):
            full_ok = comp_ok = 0
            for _ in range(points):
                dx = rng.uniform(-1, 1, n) * box * scale
                r = linprog(np.zeros(T * m), A_ub=np.vstack([FA[:, n:], A0[:, n:]]),
                            b_ub=np.concatenate([Fb - FA[:, :n] @ dx, b0 - A0[:, :n] @ dx]),
                            bounds=list(zip(loop.v_lo, loop.v_hi)), method="highs")
                full_ok += int(r.status == 0)
                comp_ok += int(qp.solve(dx).ok)
            res[f"{scale:.1f}_box"] = {"full_sampled_feasible": full_ok / points,
                                       "compressed_feasible": comp_ok / points}
        entry = {"samples": samples, "points": points, "feasible_fraction": res}
        if paper_groups > 0:
            Np = loop.info["samples_per_constraint"]
            smp_p = draw_samples(rng, Np, T, noise)
            V = np.tile(settings.v_box_fraction * (hi - lo), T)
            X = settings.domain_box_factor * box
            zlo, zhi = np.concatenate([-X, -V]), np.concatenate([X, V])
            wanted = sorted({1, max(1, T // 2), T})[:paper_groups + 1]
            lbs = []
            t0 = time.perf_counter()
            for grp in sampled_groups(mdl, K, smp_p, spec, T):
                if grp.kind.endswith("state") and grp.index == 0 and grp.step in wanted:
                    A, b = grp.one_sided()[0]
                    d = n + min(grp.step, T) * m
                    try:
                        lb = nonredundant_lower_bound(A[:, :d], b, zlo[:d], zhi[:d], rays, rng)
                    except Exception as exc:  # empty set: report it
                        lb = f"error: {exc}"
                    lbs.append({"step": grp.step, "state": mdl.states[0], "samples": Np,
                                "rays": rays, "nonredundant_at_least": lb})
            entry["exact_nonredundant_lower_bounds"] = lbs
            entry["lower_bound_time_s"] = time.perf_counter() - t0
        out[mdl.name] = entry
    return out


def _method_comparison(settings: SMPCSettings, provider, cache_dir, rng, horizon: int,
                       samples: int, points: int) -> dict:
    """compress vs exact reduction at reduced sizes (the exact one is too slow at the
    paper's): rows, design time, feasible-dx fraction and QP time (DAQP and piqp)."""
    out = {"horizon_steps": horizon, "samples": samples}
    s = settings.replace(horizon_steps=horizon, sample_count_override=samples,
                         interpolation_check_points=0)
    designs = {m: design_smpc(s.replace(reduction_method=m), models_provider=provider,
                              cache_dir=cache_dir) for m in ("compress", "exact")}
    for name in ("longitudinal", "lateral"):
        entry = {}
        dxs = [rng.uniform(-1, 1, getattr(designs["compress"], name).n)
               * getattr(designs["compress"], name).state_box * sc
               for sc in (0.1, 0.2, 0.3) for _ in range(points)]
        for method, d in designs.items():
            loop = getattr(d, name)
            rec = {"rows": loop.info["constraints_after_reduction"],
                   "rows_before_final_reduction": loop.info["rows_before_final_reduction"],
                   "design_time_s": loop.info["design_time_s"]}
            for backend in ("daqp", "piqp"):
                qp = LoopQP(loop, backend)
                res = [qp.solve(dx) for dx in dxs]
                rec[f"feasible_fraction_{backend}"] = float(np.mean([r.ok for r in res]))
                rec[f"{backend}_median_ms"] = float(np.median([r.solve_time_s for r in res]) * 1e3)
            entry[method] = rec
        out[name] = entry
    return out


def run_benchmarks(settings: SMPCSettings | None = None, models_provider=None,
                   cache_dir=None, recompute: bool = False, qp_steps: int = 2000,
                   closed_loop_steps: int = 3000, lqmpc_seconds: float = 10.0,
                   conservatism_samples: int = 500, conservatism_points: int = 10,
                   exact_count_rays: int = 2000, exact_count_groups: int = 2,
                   method_comparison: bool = True, seed: int = 1) -> dict:
    """All SMPC benchmarks at the given (default: the paper's) settings; see the module
    docstring. Returns a JSON-serializable dict."""
    settings = settings or SMPCSettings()
    from smpc_autopilot.design import default_models_provider
    provider = models_provider or default_models_provider()
    rng = np.random.default_rng(seed)
    t0 = time.perf_counter()
    design = design_smpc(settings, models_provider=provider, cache_dir=cache_dir,
                         use_cache=not recompute)
    wall = time.perf_counter() - t0
    result: dict = {"settings": {k: v for k, v in settings.to_dict().items()},
                    "cache": str(design.cache_path), "cache_hit": design.cache_hit,
                    "design_wall_time_s": wall, "offline": {}, "online": {},
                    "closed_loop": {}}
    result["offline"]["linearization_time_s"] = design.info.get("linearization_time_s")
    result["offline"]["interpolation_error"] = design.info.get("interpolation_error")
    for loop in (design.longitudinal, design.lateral):
        i = loop.info
        result["offline"][loop.name] = {
            "design_time_s": i["design_time_s"], "samples_per_constraint": i["samples_per_constraint"],
            "constraints_sampled": i["constraints_sampled"],
            "constraints_after_reduction": i["constraints_after_reduction"],
            "counts_by_kind": i["counts_by_kind"], "spectral_radius_max": loop.spectral_radius_max,
            "K": loop.K.tolist(), "feasible_at_trim": i["feasible_at_trim"],
            "recursive_feasibility_certified": i.get("recursive_feasibility_certified")}
        noise = np.array(i["noise_halfwidth_used"])
        for q_mode, qps in (("q_iid_per_step", True), ("q_constant_per_run", False)):
            cl = simulate_loop(loop, ClosedLoopSettings(closed_loop_steps, noise, q_per_step=qps,
                                                        backend="daqp"),
                               np.random.default_rng(rng.integers(2**32)))
            result["closed_loop"].setdefault(loop.name, {})[q_mode] = {
                "steps": cl.steps, "infeasible_steps": cl.infeasible_steps,
                "violation_rate": dict(zip(loop.states, cl.violation_rate.tolist())),
                "violation_ci99": dict(zip(loop.states, cl.violation_ci.tolist())),
                "epsilon": settings.epsilon}
            if qps:
                dx_seq = cl.dx_history[:qp_steps]
        result["online"][loop.name] = _replay(loop, dx_seq)
    # both loops together, per autopilot step
    both = {}
    for backend in ("piqp", "daqp"):
        ap = SMPCAutopilot(design, backend=backend)
        L, T = design.longitudinal, design.lateral
        seq_l = simulate_loop(L, ClosedLoopSettings(qp_steps, np.array(
            L.info["noise_halfwidth_used"])), np.random.default_rng(seed + 7)).dx_history
        seq_t = simulate_loop(T, ClosedLoopSettings(qp_steps, np.array(
            T.info["noise_halfwidth_used"])), np.random.default_rng(seed + 8)).dx_history
        ref = AttitudeReference(float(L.x_trim[0]), float(L.x_trim[4]), 0.0)
        times = []
        for a, b in zip(seq_l, seq_t):
            t1 = time.perf_counter()
            ap.step(L.x_trim + a, T.x_trim + b, ref)
            times.append(time.perf_counter() - t1)
        both[backend] = _stats(np.array(times[1:]))
    result["online"]["autopilot_step_both_loops"] = both
    # LQMPC at 0.01 s vs SMPC at 0.1 s, compute per simulated second (nominal linear models)
    nominal = provider(mass_scale=1.0, speed_scale=1.0, inertia_scale=1.0, dt_s=0.01)
    nominal_01 = provider(mass_scale=1.0, speed_scale=1.0, inertia_scale=1.0, dt_s=0.1)
    cmp = {}
    for backend in ("piqp", "daqp"):
        lq = LQMPCAutopilot(settings, provider, dt_s=0.01, backend=backend)
        sm = SMPCAutopilot(design, backend=backend)
        cmp[backend] = {
            "lqmpc_0.01s": _compute_per_sim_second(lq, (nominal.longitudinal, nominal.lateral),
                                                   lqmpc_seconds, rng),
            "smpc_0.1s": _compute_per_sim_second(sm, (nominal_01.longitudinal, nominal_01.lateral),
                                                 lqmpc_seconds, rng)}
        cmp[backend]["ratio_lqmpc_over_smpc"] = (
            cmp[backend]["lqmpc_0.01s"]["compute_s_per_simulated_s"]
            / cmp[backend]["smpc_0.1s"]["compute_s_per_simulated_s"])
    result["lqmpc_vs_smpc"] = cmp
    if conservatism_points > 0:
        result["conservatism"] = _conservatism(settings, design, provider, conservatism_samples,
                                               conservatism_points, rng, exact_count_rays,
                                               exact_count_groups)
    if method_comparison:
        result["methods"] = _method_comparison(settings, provider, cache_dir, rng, horizon=3,
                                               samples=150, points=10)
    return result


def format_benchmarks(r: dict) -> str:
    """A human-readable summary of :func:`run_benchmarks`' result."""
    lines = ["SMPC benchmarks", f"  design cache: {r['cache']} ({'hit' if r['cache_hit'] else 'computed'}"
             f", {r['design_wall_time_s']:.2f} s)"]
    off = r["offline"]
    lines.append(f"  linearization on the grid: {off['linearization_time_s']:.1f} s; "
                 f"interpolation error at held-out points: {off['interpolation_error']}")
    for name in ("longitudinal", "lateral"):
        o = off[name]
        lines.append(f"  {name}: design {o['design_time_s']:.1f} s, N={o['samples_per_constraint']}, "
                     f"constraints {o['constraints_sampled']:,} -> {o['constraints_after_reduction']}, "
                     f"rho_max={o['spectral_radius_max']:.4f}, feasible at trim {o['feasible_at_trim']}, "
                     f"recursive feasibility certified {o['recursive_feasibility_certified']}")
        on = r["online"][name]
        lines.append(f"    QP build+solve piqp median {on['piqp']['median_ms']:.3f} ms p99 "
                     f"{on['piqp']['p99_ms']:.3f} ms | DAQP median {on['daqp']['median_ms']:.3f} ms "
                     f"p99 {on['daqp']['p99_ms']:.3f} ms | ratio piqp/DAQP "
                     f"{on['ratio_piqp_over_daqp_median']:.2f} (median) "
                     f"{on['ratio_piqp_over_daqp_p99']:.2f} (p99) | max |dv| {on['max_abs_v_difference']}"
                     f" | max |dv_0| to a 1e-11 solve {on['max_abs_v0_difference_to_tight']}"
                     f" | unconstrained optimum feasible on "
                     f"{on['piqp']['unconstrained_optimal_share']:.1%} of steps")
        lines.append(f"    solver alone (no unconstrained check): piqp median "
                     f"{on['piqp_solver_only']['median_ms']:.3f} ms p99 "
                     f"{on['piqp_solver_only']['p99_ms']:.3f} ms | DAQP median "
                     f"{on['daqp_solver_only']['median_ms']:.3f} ms p99 "
                     f"{on['daqp_solver_only']['p99_ms']:.3f} ms | ratio "
                     f"{on['ratio_piqp_over_daqp_median_solver_only']:.2f} (median)")
        lines.append(f"    thread CPU time (immune to other processes): piqp median "
                     f"{on['piqp']['thread_cpu_median_ms']:.3f} p99 {on['piqp']['thread_cpu_p99_ms']:.3f} ms"
                     f" | DAQP median {on['daqp']['thread_cpu_median_ms']:.3f} p99 "
                     f"{on['daqp']['thread_cpu_p99_ms']:.3f} ms; not solved piqp "
                     f"{on['piqp']['not_solved']} DAQP {on['daqp']['not_solved']}")
        for mode, c in r["closed_loop"][name].items():
            viol = ", ".join(f"{k} {v:.4f} [{c['violation_ci99'][k][0]:.4f},{c['violation_ci99'][k][1]:.4f}]"
                             for k, v in c["violation_rate"].items())
            lines.append(f"    closed loop ({mode}, {c['steps']} steps): infeasible QPs "
                         f"{c['infeasible_steps']}; violation (99% CI): {viol}")
    both = r["online"]["autopilot_step_both_loops"]
    lines.append("  autopilot step (both loops): " + "; ".join(
        f"{b} median {s['median_ms']:.3f} ms p99 {s['p99_ms']:.3f} ms" for b, s in both.items()))
    for b, c in r["lqmpc_vs_smpc"].items():
        lq, sm = c["lqmpc_0.01s"], c["smpc_0.1s"]
        lines.append(f"  [{b}] LQMPC 0.01 s: {lq['compute_s_per_simulated_s'] * 1e3:.2f} ms compute per "
                     f"simulated s; SMPC 0.1 s: {sm['compute_s_per_simulated_s'] * 1e3:.2f} ms; ratio "
                     f"{c['ratio_lqmpc_over_smpc']:.2f}")
    if "conservatism" in r:
        for name, c in r["conservatism"].items():
            ff = "; ".join(f"{k}: full {v['full_sampled_feasible']:.2f} compressed {v['compressed_feasible']:.2f}"
                           for k, v in c["feasible_fraction"].items())
            lines.append(f"  conservatism {name} (N={c['samples']}, {c['points']} random dx): {ff}")
            for lb in c.get("exact_nonredundant_lower_bounds", []):
                lines.append(f"    exact reduction would keep >= {lb['nonredundant_at_least']} of "
                             f"{lb['samples']} rows ({lb['state']} upper, step {lb['step']}, "
                             f"{lb['rays']} rays)")
    if "methods" in r:
        m = r["methods"]
        lines.append(f"  reduction methods at T={m['horizon_steps']}, N={m['samples']} "
                     "(rows, design s, feasible fraction of random dx, QP median ms):")
        for name in ("longitudinal", "lateral"):
            for method, e in m[name].items():
                lines.append(f"    {name} {method}: rows {e['rows_before_final_reduction']} -> "
                             f"{e['rows']}, design {e['design_time_s']:.1f} s, feasible "
                             f"{e['feasible_fraction_daqp']:.2f}, DAQP {e['daqp_median_ms']:.3f} ms, "
                             f"piqp {e['piqp_median_ms']:.3f} ms")
    return "\n".join(lines)
