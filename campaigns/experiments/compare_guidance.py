"""``python -m campaigns.experiments.compare_guidance MISSION``: the paper's guidance, L1 and
NPFG compared.

    python -m campaigns.experiments.compare_guidance paddy --runs 2 --wind 1 5 8 --out DIR

Flies every law at every wind level with the same Monte Carlo draws
(:mod:`campaigns.experiments.guidance_comparison`) and writes ``DIR/<law>-<wind>mps/`` (one campaign
each, resumable: rerun with the same ``--out`` to finish), ``DIR/guidance.json`` (one row
per law and wind: runs, completed, CTE RMS and max on straights, overshoot, mission time,
battery used, fallback share), ``DIR/guidance.md`` (the same as a table, with the reason
of every run that did not complete) and ``DIR/tracks.png`` (the tracks of each wind level
overlaid, and a zoom on a lane end or corner).

Exit status: 0 when every run completed its mission, 1 otherwise (all files written),
2 for bad input (one line on stderr, nothing written).
"""

from __future__ import annotations

import math
import sys

from campaigns.cli import RaisingParser, UsageError, output_folder
from campaigns.experiments.guidance_comparison import (WIND_LEVELS_MPS, guidance_table,
                                                       run_comparison, tracks_figure)
from campaigns.scenarios import MISSIONS, ScenarioError, check_mission_file, resolve_scenario
from campaigns.settings import CampaignSettings, SettingsError
from guidance.laws import GUIDANCE_LAWS

__all__ = ["main"]

PROG = "campaigns.experiments.compare_guidance"


def _parser() -> RaisingParser:
    p = RaisingParser(prog=f"python -m {PROG}", description=__doc__.split("\n\n")[0])
    p.add_argument("mission", help=f"{' | '.join(MISSIONS)} | path to a .plan / .waypoints file")
    p.add_argument("--runs", type=int, default=5, help="Monte Carlo runs per law and wind (5)")
    p.add_argument("--wind", type=float, nargs="+", default=list(WIND_LEVELS_MPS),
                   metavar="MPS", help="wind levels, m/s toward the mission's direction "
                   "(default 1 5 8)")
    p.add_argument("--laws", nargs="+", choices=GUIDANCE_LAWS, default=list(GUIDANCE_LAWS),
                   help="laws to fly (default all)")
    p.add_argument("--out", metavar="DIR", default=None,
                   help="output folder (default results/guidance-<mission>-<UTC time>)")
    p.add_argument("--seed", type=int, default=0, help="campaign seed, one for all (0)")
    p.add_argument("--workers", type=int, default=0, help="processes per campaign (0: all "
                   "cores)")
    p.add_argument("--uncertainty", type=float, default=None,
                   help="half-width of the mass/speed/inertia factors (default 0.3)")
    p.add_argument("--turbulence", type=float, default=None, metavar="W20",
                   help="Dryden W20, m/s (default 1.0; 0: steady wind only)")
    p.add_argument("--no-plots", action="store_true", help="skip tracks.png")
    return p


def main(argv: list[str] | None = None) -> int:
    """Run the CLI; returns the exit status."""
    try:
        args = _parser().parse_args(argv)
        if not 1 <= args.runs <= 100_000:
            raise UsageError(f"--runs: expected an integer in 1..100000, got {args.runs}")
        if args.workers < 0:
            raise UsageError(f"--workers: expected an integer >= 0, got {args.workers}")
        winds = tuple(dict.fromkeys(float(w) for w in args.wind))
        for wind in winds:
            if not (math.isfinite(wind) and 0.0 <= wind <= 20.0):
                raise UsageError(f"--wind: expected speeds in [0, 20] m/s, got {wind:g}")
        laws = tuple(dict.fromkeys(args.laws))
        scenario = resolve_scenario(args.mission)
        extra = {k: v for k, v in (("uncertainty", args.uncertainty),
                                   ("turbulence_w20_mps", args.turbulence)) if v is not None}
        base = CampaignSettings(scenario=scenario.name, mission_path=str(scenario.path),
                                seed=args.seed, runs=args.runs,
                                wind_to_deg=scenario.wind_to_deg, **extra)
        check_mission_file(base.mission_path)
        out = output_folder(args.out, f"guidance-{scenario.name}")
    except (UsageError, SettingsError, ScenarioError) as exc:
        print(f"{PROG}: error: {' '.join(str(exc).split())}", file=sys.stderr)
        return 2

    def log(text: str) -> None:
        print(f"{PROG}: {text}", file=sys.stderr, flush=True)

    try:
        rows = run_comparison(base, out, laws=laws, winds_mps=winds, workers=args.workers,
                              log=log)
    except KeyboardInterrupt:
        log(f"interrupted; the runs on disk are kept: rerun with --out {out} to resume")
        return 130
    if not args.no_plots:
        log(f"wrote {tracks_figure(out, base, laws, winds)}")
    sys.stdout.write(guidance_table(rows, base))
    log(f"wrote {out / 'guidance.json'} and {out / 'guidance.md'}")
    return 0 if all(row["completed"] == row["runs"] for row in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
