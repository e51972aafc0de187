"""Check the generated C step of the SMPC against the Python step, and measure it on the AVR.

Set-up (Debian/Ubuntu, once): ``apt-get install -y gcc-avr avr-libc simavr`` (without them
only the host check runs, and the AVR figures are reported as skipped).

    python scripts/embedded_check.py [--settings TOML] [--mission paddy] [--sim-time-s 60]
        [--seed 7] [--avr-steps 40] [--out DIR] [--tolerance 1e-4] [--json]

1. generates the C for the design (``python scripts/codegen_smpc.py``'s files) in DIR;
2. flies a short SIL flight and records every loop step (x, r, u_trim);
3. host: the C (single precision, ctypes) against ``LoopController.regulate`` (double, piqp)
   on every recorded step, in order;
4. ``avr-gcc -mmcu=atxmega256a3u``: flash and static RAM (``avr-size -A``);
5. ``atmega1284p`` in simavr: cycles of both loops' step on ``--avr-steps`` consecutive
   recorded steps (the window around the step with the most host iterations), the stack's
   high-water mark (canary), against the 3.2 M cycle budget (32 MHz x 0.1 s).

``--json`` prints ``flash_bytes``, ``ram_bytes`` (static RAM + measured stack),
``worst_cycles``, ``median_cycles``, ``max_command_diff`` and the details. Exit 0 when every
step's commands agree within ``--tolerance`` and the AVR figures fit the chip, 1 when not,
2 for bad input.
"""

from __future__ import annotations

import json
import tempfile
from pathlib import Path

import numpy as np


from campaigns.cli import OneLineParser, fail


def _parser() -> OneLineParser:
    p = OneLineParser(prog="embedded_check.py",
                      description="Generated C step: host check, AVR size, simavr cycles.")
    p.add_argument("--settings",
                   help="SMPC design settings TOML, an [smpc] table (default: the defaults)")
    p.add_argument("--mission", default="paddy", help="campaigns/<mission>.plan")
    p.add_argument("--sim-time-s", type=float, default=60.0)
    p.add_argument("--seed", type=int, default=7)
    p.add_argument("--avr-steps", type=int, default=40,
                   help="consecutive recorded steps run in simavr (0: none)")
    p.add_argument("--out", help="folder for the generated and built files (default: temp)")
    p.add_argument("--tolerance", type=float, default=1e-4)
    p.add_argument("--max-iterations", type=int, default=None)
    p.add_argument("--soft-iterations", type=int, default=None)
    p.add_argument("--no-warm-start", action="store_true",
                   help="start the hard QP from no active row, not the previous step's")
    p.add_argument("--json", action="store_true")
    return p


def record_flight(mission: str = "paddy", sim_time_s: float = 60.0, seed: int = 7,
                  smpc=None):
    """Fly ``mission`` (a scenario name or a mission file) for ``sim_time_s`` with the first
    run of a campaign seeded ``seed``, the SMPC designed from ``smpc`` (an
    :class:`~smpc_autopilot.settings.SMPCSettings`; None: the defaults), and record every
    SMPC loop step: the states, references and reference inputs of
    :class:`smpc_autopilot.embedded.FlightSteps`."""
    from campaigns.montecarlo import draw_runs
    from campaigns.scenarios import resolve_scenario
    from campaigns.settings import CampaignSettings
    from campaigns.sil import loop as sil
    from smpc_autopilot import embedded as emb

    plan = resolve_scenario(mission).path
    extra = {} if smpc is None else {"smpc": smpc}
    settings = CampaignSettings(scenario=mission, mission_path=str(plan), runs=1, seed=seed,
                                max_sim_time_s=float(sim_time_s), **extra)
    spec = draw_runs(settings)[0]
    rows = {name: {"x": [], "r": [], "u_trim": [], "kind": []} for name in emb.LOOP_NAMES}

    def observe(state, reference, out, phi_ref):
        if out is None:
            return
        cmd = out.command
        for name, x, rec, u in (("longitudinal", state.longitudinal, out.longitudinal,
                                 (cmd.throttle, cmd.elevator)),
                                ("lateral", state.lateral, out.lateral, (cmd.aileron,))):
            x = np.asarray(x, float)
            r = rows[name]
            r["x"].append(x)
            r["r"].append(x - np.asarray(rec.dx_qp, float))
            r["u_trim"].append(np.asarray(u, float) - np.asarray(rec.du, float))
            r["kind"].append(emb.KIND_CODES[rec.fallback_kind])

    sil.fly(settings, spec, observer=observe)
    loops = {name: {k: np.array(v) for k, v in r.items()} for name, r in rows.items()}
    return emb.FlightSteps(loops=loops, mission=mission, sim_time_s=float(sim_time_s), seed=seed)



def check(args) -> dict:
    from smpc_autopilot import embedded as emb
    from smpc_autopilot.codegen import CodegenSettings, generate
    from smpc_autopilot.design import design_smpc
    from campaigns.config import load_settings
    from smpc_autopilot.settings import SMPCSettings

    settings = (load_settings(args.settings, SMPCSettings, "smpc") if args.settings
                else SMPCSettings())
    kw = {k: v for k, v in (("max_iterations", args.max_iterations),
                            ("soft_iterations", args.soft_iterations)) if v is not None}
    cs = CodegenSettings(**kw, warm_start=not args.no_warm_start)
    design = design_smpc(settings)
    out = Path(args.out) if args.out else Path(tempfile.mkdtemp(prefix="mh850_c_"))
    manifest = generate(design, out, cs)
    steps = record_flight(args.mission, args.sim_time_s, args.seed, settings)
    py = emb.python_steps(design, steps, soft_fallback=cs.soft_iterations > 0)
    host = emb.host_steps(emb.HostStep(emb.build_host(out)), steps)
    loops = {}
    worst_diff = 0.0
    for name in ("longitudinal", "lateral"):
        diff = np.max(np.abs(host[name]["u"] - py[name]["u"]), axis=1)
        worst_diff = max(worst_diff, float(diff.max()))
        hard = host[name]["kind"] == 0
        loops[name] = {
            **manifest["loops"][name],
            "max_command_diff": float(diff.max()),
            "median_command_diff": float(np.median(diff)),
            "steps_within_tolerance": int(np.sum(diff <= args.tolerance)),
            "worst_steps": [int(i) for i in np.argsort(diff)[::-1][:5]],
            "iterations_max": int(host[name]["iterations"].max()),
            "iterations_median": float(np.median(host[name]["iterations"])),
            "iterations_max_hard_steps": int(host[name]["iterations"][hard].max(initial=0)),
            "active_rows_max": int(host[name]["active"].max()),
            "kinds_c": np.bincount(host[name]["kind"], minlength=3).tolist(),
            "kinds_python": np.bincount(py[name]["kind"], minlength=3).tolist(),
            "kinds_flight": np.bincount(steps.loops[name]["kind"], minlength=3).tolist(),
            "kind_mismatches": int(np.sum(host[name]["kind"] != py[name]["kind"])),
        }
    result = {"design_key": design.key, "steps": steps.steps, "mission": args.mission,
              "sim_time_s": args.sim_time_s, "seed": args.seed, "out": str(out),
              "solver_settings": manifest["settings"], "tolerance": args.tolerance,
              "max_command_diff": worst_diff, "loops": loops,
              "flash_bytes": None, "ram_bytes": None, "worst_cycles": None,
              "median_cycles": None}
    missing = emb.avr_toolchain()
    if missing:
        result["avr_skipped"] = missing
        return result
    size = emb.avr_sizes(out)
    result["avr_size"] = size
    result["flash_bytes"] = size["flash_bytes"]
    if args.avr_steps > 0:
        its = host["longitudinal"]["iterations"] + host["lateral"]["iterations"]
        n = min(args.avr_steps, steps.steps)
        first = int(np.clip(int(np.argmax(its)) - n // 2, 0, steps.steps - n))
        sim = emb.simavr_cycles(out, steps, first, n)
        ref = np.hstack([host["longitudinal"]["u"], host["lateral"]["u"]])[first:first + n]
        result["simavr"] = {
            "mcu": emb.AVR_SIM_MCU, "first_step": first, "steps": n,
            "cycles": sim.cycles.tolist(), "stack_bytes": sim.stack_bytes,
            "static_ram_bytes": sim.static_ram_bytes, "flash_bytes": sim.flash_bytes,
            "iterations": sim.iterations.tolist(),
            "max_command_diff_to_host": float(np.max(np.abs(sim.u - ref))),
        }
        result["worst_cycles"] = int(sim.cycles.max())
        result["median_cycles"] = float(np.median(sim.cycles))
        result["worst_cycles_share_of_budget"] = result["worst_cycles"] / emb.CYCLE_BUDGET
        result["ram_bytes"] = size["static_ram_bytes"] + sim.stack_bytes
    return result


def _fits(result: dict) -> bool:
    from smpc_autopilot import embedded as emb

    ok = result["max_command_diff"] <= result["tolerance"]
    if result.get("flash_bytes") is not None:
        ok &= result["flash_bytes"] <= 256 * 1024
    if result.get("ram_bytes") is not None:
        ok &= result["ram_bytes"] <= emb.AVR_SIM_MCU_SRAM_BYTES
    if result.get("worst_cycles") is not None:
        ok &= result["worst_cycles"] <= emb.CYCLE_BUDGET
    return bool(ok)


def _print(result: dict) -> None:
    print(f"design {result['design_key']}: {result['steps']} steps of {result['mission']} "
          f"({result['sim_time_s']} s, seed {result['seed']}), C in {result['out']}")
    for name, r in result["loops"].items():
        print(f"{name}: {r['decisions']} decisions, {r['rows']} rows; command diff max "
              f"{r['max_command_diff']:.3g} (median {r['median_command_diff']:.3g}), "
              f"{r['steps_within_tolerance']} of {result['steps']} steps within "
              f"{result['tolerance']:g}; iterations max {r['iterations_max']} "
              f"(median {r['iterations_median']:g}); kinds C {r['kinds_c']}, Python "
              f"{r['kinds_python']}")
    if "avr_skipped" in result:
        print(f"AVR: skipped ({result['avr_skipped']})")
        return
    print(f"atxmega256a3u: flash {result['flash_bytes']} B, static RAM "
          f"{result['avr_size']['static_ram_bytes']} B")
    if result.get("simavr"):
        s = result["simavr"]
        print(f"atmega1284p (simavr), steps {s['first_step']}..{s['first_step'] + s['steps'] - 1}:"
              f" cycles worst {result['worst_cycles']}, median {result['median_cycles']:.0f} "
              f"({100 * result['worst_cycles_share_of_budget']:.0f} % of 3.2 M); stack "
              f"{s['stack_bytes']} B, RAM {result['ram_bytes']} B of 16384")


def main(argv=None) -> int:
    args = _parser().parse_args(argv)
    from smpc_autopilot.settings import SettingsError

    if not (args.sim_time_s > 0 and np.isfinite(args.sim_time_s)):
        fail("embedded_check.py: --sim-time-s must be a positive number of seconds")
    if args.avr_steps < 0:
        fail("embedded_check.py: --avr-steps must be >= 0")
    if not (args.tolerance > 0):
        fail("embedded_check.py: --tolerance must be positive")
    try:
        result = check(args)
    except (SettingsError, ValueError) as exc:
        fail(f"embedded_check.py: {exc}")
    if args.json:
        print(json.dumps(result, indent=2))
    else:
        _print(result)
    return 0 if _fits(result) else 1


if __name__ == "__main__":
    raise SystemExit(main())
