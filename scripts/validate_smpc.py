"""``python scripts/validate_smpc.py``: the chance-constraint guarantee on the linear models.

A Monte Carlo of the closed loop on the cached design's own uncertain linear models, the
theory's premise (:func:`smpc_autopilot.validation.linear_monte_carlo`): independent runs
from start states in the first-step set, q drawn i.i.d. per step (``iid``) and, on the same
draws, held fixed per run (``fixed``), w uniform in the design's W; per state and prediction
step the share of runs outside Table III's box with its one-sided Clopper-Pearson upper
bound, the same for the first QP's prediction flown open loop, and the share of steps whose
hard QP was not solved.

    python scripts/validate_smpc.py [--runs 1000] [--steps 15] [--json] [--confidence 0.99]
                                    [--seed 0] [--start-fraction 0.25] [--workers 0]

Exit status: 0 done (whatever the verdicts), 2 bad input (one line on stderr).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from campaigns.cli import RaisingParser, UsageError
from campaigns.tables import percent

__all__ = ["main", "build_parser", "format_linear_check"]

PROG = "validate_smpc.py"


def build_parser() -> RaisingParser:
    from smpc_autopilot.validation import LinearCheckSettings

    d = LinearCheckSettings()
    p = RaisingParser(prog=f"python scripts/{PROG}", description=__doc__.split("\n\n")[0])
    p.add_argument("--runs", type=int, default=d.runs,
                   help=f"independent runs per premise (default {d.runs})")
    p.add_argument("--steps", type=int, default=d.steps,
                   help="closed-loop steps per run (default: the design's horizon)")
    p.add_argument("--json", action="store_true", help="print the JSON record")
    p.add_argument("--confidence", type=float, default=d.confidence,
                   help=f"of the one-sided Clopper-Pearson bounds (default {d.confidence})")
    p.add_argument("--seed", type=int, default=d.seed, help=f"root seed (default {d.seed})")
    p.add_argument("--start-fraction", type=float, default=d.start_fraction,
                   help="start states drawn in this fraction of Table III's box, kept where "
                        f"the QP is feasible (default {d.start_fraction})")
    p.add_argument("--workers", type=int, default=0, help="processes (0: all cores)")
    p.add_argument("--backend", choices=("piqp", "daqp"), default=d.backend,
                   help=f"QP solver (default {d.backend})")
    p.add_argument("--cache-dir", type=Path, default=None,
                   help="design cache (default: $MH850_CACHE_DIR or ~/.cache/mh850/smpc)")
    return p


def _pct(x: float) -> str:
    return percent(x, ".2f")


def format_linear_check(result: dict) -> str:
    """The check as text: per premise one row per state, the infeasible shares, the notes."""
    s = result["settings"]
    lines = [f"{s['runs']} runs x {s['steps']} closed-loop steps per premise, start states in "
             f"{s['start_fraction']:g} x Table III's box where the QP is feasible; epsilon "
             f"{result['epsilon']:g}, one-sided Clopper-Pearson bounds at confidence "
             f"{result['confidence']:g}; shares of runs outside the box at the worst step, %"]
    for premise in ("iid", "fixed"):
        res = result[premise]
        lines.append(f"{premise}: {res['premise']}")
        lines.append(f"{'state':>11} {'closed':>7} {'upper':>6} {'step':>4} {'max/box':>7}   "
                     f"{'predicted':>9} {'upper':>6} {'max/box':>7}  verdict (closed, predicted)")
        pred = res["prediction"]["states"]
        for name, e in res["states"].items():
            p = pred[name]
            lines.append(f"{name:>11} {_pct(e['violation_share']):>7} {_pct(e['upper_bound']):>6} "
                         f"{e['worst_step']:>4} {e['max_abs_over_bound']:>7.3f}   "
                         f"{_pct(p['violation_share']):>9} {_pct(p['upper_bound']):>6} "
                         f"{p['max_abs_over_bound']:>7.3f}  {e['verdict']}, {p['verdict']}")
        for name, e in res["prediction"]["inputs"].items():
            lines.append(f"{name:>11} {'':>7} {'':>6} {'':>4} {'':>7}   "
                         f"{_pct(e['violation_share']):>9} {_pct(e['upper_bound']):>6} "
                         f"{'':>7}  -, {e['verdict']}")
        inf = ", ".join(f"{loop} {v['infeasible']}/{v['steps']} ({_pct(v['infeasible_share'])} "
                        f"%, in {v['runs_with_infeasible']} runs)"
                        for loop, v in res["infeasible"].items())
        lines.append(f"hard QP not solved: {_pct(res['infeasible_share'])} % of loop steps; "
                     f"{inf}")
    lines += [f"note: {n}" for n in result["notes"]]
    lines.append(f"wall time {result['wall_time_s']:.1f} s on {result['workers']} process(es)")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """Run the CLI; returns the exit status."""
    from smpc_autopilot.validation import LinearCheckError, LinearCheckSettings

    try:
        args = build_parser().parse_args(argv)
        if args.workers < 0:
            raise UsageError(f"--workers: expected an integer >= 0, got {args.workers}")
        settings = LinearCheckSettings(runs=args.runs, steps=args.steps,
                                       start_fraction=args.start_fraction,
                                       confidence=args.confidence, seed=args.seed,
                                       backend=args.backend)
        if args.backend == "daqp":
            try:
                import daqp  # noqa: F401
            except ImportError:
                raise UsageError("--backend daqp: daqp is not installed "
                                 "(pip install -e '.[test]')") from None
    except (UsageError, LinearCheckError) as exc:
        print(f"{PROG}: error: {' '.join(str(exc).split())}", file=sys.stderr)
        return 2

    from smpc_autopilot.design import design_smpc
    from smpc_autopilot.settings import SMPCSettings
    from smpc_autopilot.validation import linear_monte_carlo

    design_settings = SMPCSettings()
    design = design_smpc(design_settings, cache_dir=args.cache_dir)
    print(f"{PROG}: design {design.cache_path} ({'cached' if design.cache_hit else 'computed'})",
          file=sys.stderr)
    try:
        result = linear_monte_carlo(design.longitudinal, design.lateral, settings,
                                    epsilon=design_settings.epsilon, workers=args.workers)
    except LinearCheckError as exc:
        print(f"{PROG}: error: {' '.join(str(exc).split())}", file=sys.stderr)
        return 2
    result["design"] = {"cache": str(design.cache_path), "key": design.key,
                        "delta": design_settings.delta}
    print(json.dumps(result, indent=1) if args.json else format_linear_check(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())
