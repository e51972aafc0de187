"""``python -m campaigns.experiments.compare_controllers``: SMPC at 0.1 s against LQMPC at 0.01 s.

The paper's comparison: the urban mission flown by both controllers with the same Q, R and
horizon, nominal aircraft, a fixed-direction wind of 1 m/s plus turbulence. Writes to
``OUT`` (default ``results/compare-<scenario>-<UTC time>``):

* ``runs/smpc.csv``, ``runs/lqmpc.csv`` - the two 10 Hz logs,
* ``comparison.json`` and ``comparison.md`` - compute per simulated second, battery left,
  CTE, violations, QP effort, the shares of loop steps served by the hard QP, the soft QP
  and the feedback (over every step: the LQMPC's ten per log row), side by side,
* ``trajectory_3d.png`` - both 3D trajectories over the planned path.

Exit status 0 when both flights completed, 1 otherwise, 2 for bad input.
"""

from __future__ import annotations

import json
import sys
from concurrent.futures import ProcessPoolExecutor
from dataclasses import replace
from pathlib import Path

import numpy as np

from campaigns.cli import RaisingParser, UsageError, output_folder
from campaigns.sil.flight_log import atomic_write_text
from campaigns.sil.loop_steps import KINDS, LOOPS, pooled, shares
from campaigns.metrics import DEVIATION_BOUNDS
from campaigns.montecarlo import RunSpec, draw_run, run_seed
from campaigns.scenarios import ScenarioError, resolve_scenario
from campaigns.tables import markdown_header, markdown_row, number, percent
from campaigns.settings import CONTROLLERS, CampaignSettings, SettingsError

__all__ = ["compare", "comparison_table", "main"]

PROG = "campaigns.experiments.compare_controllers"


def comparison_spec(settings: CampaignSettings, wind_mps: float) -> RunSpec:
    """Nominal aircraft (all factors 1), wind ``wind_mps`` along the mission's direction,
    turbulence seed of run 0 of ``settings.seed``."""
    drawn = draw_run(0, run_seed(settings.seed, 0), 0.0, 0.0, settings.wind_to_deg)
    return replace(drawn, wind_mps=float(wind_mps))


def _fly(settings: CampaignSettings, spec: RunSpec):
    from campaigns.runner import execute_run

    return execute_run(settings, spec)


def compare(base: CampaignSettings, out_dir: str | Path, *, wind_mps: float = 1.0,
            lqmpc_dt_s: float = 0.01, smpc_dt_s: float = 0.1, workers: int = 2) -> dict:
    """Fly both controllers on ``base``'s mission and write the comparison into ``out_dir``.

    Returns the comparison record (also written as ``comparison.json``).
    """
    out_dir = Path(out_dir)
    (out_dir / "runs").mkdir(parents=True, exist_ok=True)
    spec = comparison_spec(base, wind_mps)
    variants = {
        "smpc": replace(base, controller="smpc", controller_dt_s=smpc_dt_s, runs=1),
        "lqmpc": replace(base, controller="lqmpc", controller_dt_s=lqmpc_dt_s, runs=1),
    }
    if workers > 1:
        with ProcessPoolExecutor(max_workers=2) as pool:
            futures = {name: pool.submit(_fly, s, spec) for name, s in variants.items()}
            outcomes = {name: f.result() for name, f in futures.items()}
    else:
        outcomes = {name: _fly(s, spec) for name, s in variants.items()}
    rows = {}
    for name, outcome in outcomes.items():
        if outcome.log is not None:
            outcome.log.write_csv(out_dir / "runs" / f"{name}.csv")
        record = outcome.record.to_dict()
        record["controller"] = name
        record["controller_dt_s"] = variants[name].controller_dt_s
        rows[name] = record
    result = {"scenario": base.scenario, "mission_path": base.mission_path,
              "seed": base.seed, "wind_mps": wind_mps, "wind_to_deg": base.wind_to_deg,
              "controllers": rows}
    atomic_write_text(out_dir / "comparison.json", json.dumps(result, indent=1) + "\n")
    atomic_write_text(out_dir / "comparison.md", comparison_table(result))
    logs = {name: o.log for name, o in outcomes.items() if o.log is not None and len(o.log)}
    if logs:
        trajectory_3d(logs, base, out_dir / "trajectory_3d.png")
    return result


def comparison_table(result: dict) -> str:
    """The comparison as a markdown table, one column per controller."""
    rows = result["controllers"]
    names = list(rows)
    lines = [f"# {result['scenario']}: SMPC vs LQMPC "
             f"(nominal aircraft, wind {result['wind_mps']:g} m/s toward "
             f"{result['wind_to_deg']:g} deg, turbulence on)", "",
             *markdown_header(["quantity"] + [
                 f"{n.upper()} at {rows[n]['controller_dt_s']:g} s" for n in names])]

    def line(label, key, spec, scale=1.0):
        values = [rows[n].get(key) for n in names]
        lines.append(markdown_row([label] + [
            number(v * scale if isinstance(v, float) else v, spec) for v in values]))

    lines.append(markdown_row(["status"] + [
        rows[n]["status"] + (f": {rows[n]['reason']}" if rows[n].get("reason") else "")
        for n in names]))
    line("simulated time [s]", "sim_time_s", ".1f")
    line("wall time [s]", "wall_time_s", ".1f")
    line("wall / simulated time [%]", "wall_per_sim", ".2f", 100.0)
    line("autopilot compute per simulated s [%]", "compute_per_sim_s", ".2f", 100.0)
    line("QP solve median [ms]", "qp_median_ms", ".3f")
    line("QP solve p99 [ms]", "qp_p99_ms", ".3f")
    line("fallbacks", "fallbacks", "d")
    run_shares = {n: shares(pooled([rows[n].get("loop_steps")])) for n in names}
    for loop in LOOPS:
        lines.append(markdown_row([f"{loop} steps: hard QP / soft QP / feedback [%]"] + [
            " / ".join(percent(run_shares[n][loop][k], ".1f") for k in KINDS)
            for n in names]))
    line("battery left [%]", "battery_left_pct", ".1f")
    line("battery used [% points]", "battery_used_pct", ".2f")
    line("CTE RMS on straights [m]", "cte_rms_m", ".2f")
    line("CTE max on straights [m]", "cte_max_m", ".2f")
    line("waypoints reached", "waypoints_reached", "d")
    for state, bound in DEVIATION_BOUNDS.items():
        values = [(rows[n].get("violation_fraction") or {}).get(state) for n in names]
        maxima = [(rows[n].get("violation_max") or {}).get(state) for n in names]
        lines.append(markdown_row([f"samples outside \\|{state}\\| <= {bound:g} [%] (max)"] + [
            "n/a" if v is None else f"{percent(v, '.2f')} ({m:.3g})"
            for v, m in zip(values, maxima)]))
    return "\n".join(lines) + "\n"


def trajectory_3d(logs: dict, settings: CampaignSettings, path: Path) -> None:
    """Both flights in 3D (east, north, h) over the planned path: SMPC red, LQMPC black."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from campaigns.figures import planned_path

    north, east = planned_path(settings.mission_path)
    colors = {"smpc": "red", "lqmpc": "black"}
    fig = plt.figure(figsize=(10, 8))
    ax = fig.add_subplot(projection="3d")
    h0 = float(np.median(np.concatenate([log["h_ref_m"] for log in logs.values()])))
    ax.plot(east, north, np.full_like(east, h0), color="tab:blue", lw=1, ls="--",
            label="planned path")
    for name, log in logs.items():
        ax.plot(log["east_m"], log["north_m"], log["h_m"], color=colors.get(name, "gray"),
                lw=1.0, label=f"{name.upper()}")
    ax.set_xlabel("east [m]")
    ax.set_ylabel("north [m]")
    ax.set_zlabel("h [m]")
    all_h = np.concatenate([log["h_m"] for log in logs.values()])
    ax.set_zlim(min(all_h.min(), h0 - 5), max(all_h.max(), h0 + 5))
    # horizontal axes to scale with each other; height exaggerated to a third of the width
    spans = []
    for planned, column, setter in ((east, "east_m", ax.set_xlim), (north, "north_m",
                                                                     ax.set_ylim)):
        values = np.concatenate([planned] + [log[column] for log in logs.values()])
        span = max(float(np.ptp(values)), 50.0) * 1.05
        centre = 0.5 * (float(values.min()) + float(values.max()))
        setter(centre - span / 2, centre + span / 2)
        spans.append(span)
    ax.set_box_aspect((spans[0], spans[1], 0.35 * max(spans)))
    ax.set_title(f"{settings.scenario}: LQMPC (black) and SMPC (red) 3D trajectories")
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    p = RaisingParser(prog=f"python -m {PROG}", description=__doc__.split("\n\n")[0])
    p.add_argument("scenario", nargs="?", default="urban")
    p.add_argument("--out", default=None)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--wind", type=float, default=1.0, help="wind intensity, m/s")
    p.add_argument("--smpc-dt", type=float, default=CONTROLLERS["smpc"])
    p.add_argument("--lqmpc-dt", type=float, default=CONTROLLERS["lqmpc"])
    p.add_argument("--max-sim-time", type=float, default=0.0)
    p.add_argument("--workers", type=int, default=2, help="1: fly one after the other")
    try:
        args = p.parse_args(argv)
        scenario = resolve_scenario(args.scenario)
        base = CampaignSettings(scenario=scenario.name, mission_path=str(scenario.path),
                                seed=args.seed, runs=1, wind_max_mps=abs(args.wind),
                                wind_to_deg=scenario.wind_to_deg,
                                max_sim_time_s=args.max_sim_time)
        for dt, name in ((args.smpc_dt, "smpc"), (args.lqmpc_dt, "lqmpc")):
            try:
                replace(base, controller=name, controller_dt_s=dt)
            except SettingsError as exc:  # named by this CLI's option, not campaigns.run's
                raise UsageError(f"--{name}-dt: {str(exc).split(': ', 1)[-1]}") from None
        if args.workers < 1:
            raise UsageError("--workers: expected an integer >= 1")
        out = output_folder(args.out, f"compare-{scenario.name}")
    except (UsageError, SettingsError, ScenarioError) as exc:
        print(f"{PROG}: error: {exc}", file=sys.stderr)
        return 2
    result = compare(base, out, wind_mps=args.wind, lqmpc_dt_s=args.lqmpc_dt,
                     smpc_dt_s=args.smpc_dt, workers=args.workers)
    sys.stdout.write(comparison_table(result))
    print(f"{PROG}: wrote {out}", file=sys.stderr)
    return 0 if all(r["status"] == "completed" for r in result["controllers"].values()) else 1


if __name__ == "__main__":
    sys.exit(main())
