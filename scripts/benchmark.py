#!/usr/bin/env python3
"""Benchmarks of the project, as ratios measured in one run on this machine.

    python scripts/benchmark.py                # every section
    python scripts/benchmark.py --only plant   # one section: plant, smpc, sil
    python scripts/benchmark.py --json         # one JSON object

Sections: ``plant`` (JSBSim steps/s bare, through the Plant, with 10 Hz state reads);
``smpc`` (offline design time, online QP time for piqp against a second solver, LQMPC at
0.01 s against SMPC at 0.1 s); ``sil`` (the SIL loop against bare JSBSim stepping of the
same number of steps; real-time factor of the urban mission; a campaign with 2 workers
against 1).
"""

from __future__ import annotations

import json
import os
import sys


from campaigns.cli import OneLineParser

SECTIONS = ("plant", "smpc", "sil")


def _section(name: str, args) -> dict:
    if name == "plant":
        from bench_plant import run_benchmarks
        return run_benchmarks(steps=args.steps)
    if name == "smpc":
        from bench_smpc import run_benchmarks
        return run_benchmarks()
    from bench_sil import run_benchmarks
    return run_benchmarks(sim_time_s=args.sil_sim_time, scaling_runs=args.scaling_runs,
                          scaling_sim_time_s=args.scaling_sim_time,
                          scaling_repeats=args.scaling_repeats)


def _print(name: str, result: dict, indent: str = "  ") -> None:
    print(f"{indent}{name}:")
    for key, value in result.items():
        if isinstance(value, dict):
            _print(key, value, indent + "  ")
        elif isinstance(value, float):
            print(f"{indent}  {key:42s} {value:,.4g}")
        else:
            print(f"{indent}  {key:42s} {value}")


def main(argv: list[str] | None = None) -> int:
    parser = OneLineParser(prog="benchmark.py", description=__doc__)
    parser.add_argument("--only", choices=SECTIONS, action="append",
                        help="run only this section (repeatable)")
    parser.add_argument("--steps", type=int, default=20000, help="plant steps (20000)")
    parser.add_argument("--sil-sim-time", type=float, default=0.0,
                        help="simulated seconds of the SIL flight; 0 = the whole urban mission")
    parser.add_argument("--scaling-runs", type=int, default=20,
                        help="runs of the 1-against-2-workers campaign (20; 0 = skip it)")
    parser.add_argument("--scaling-sim-time", type=float, default=60.0,
                        help="simulated seconds per run of that campaign (60)")
    parser.add_argument("--scaling-repeats", type=int, default=3,
                        help="pairs of 1- and 2-worker campaigns; the median pair's ratio is "
                             "reported (3)")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    if args.steps < 100:
        parser.error("--steps must be at least 100")
    if args.scaling_runs < 0 or args.scaling_runs == 1:
        parser.error("--scaling-runs must be 0 or at least 2")
    if args.scaling_repeats < 1:
        parser.error("--scaling-repeats must be at least 1")
    if args.scaling_sim_time <= 0:
        parser.error("--scaling-sim-time must be positive")
    if not 0.0 <= args.sil_sim_time < float("inf"):  # NaN too
        parser.error("--sil-sim-time must be seconds >= 0 (0 = the whole urban mission)")
    results = {}
    for name in args.only or SECTIONS:
        try:
            results[name] = _section(name, args)
        except ImportError as error:
            results[name] = {"not_available": str(error)}
    results["machine"] = {"cpu_count": os.cpu_count(), "python": sys.version.split()[0]}
    if args.json:
        print(json.dumps(results))
    else:
        for name, result in results.items():
            _print(name, result, "")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
