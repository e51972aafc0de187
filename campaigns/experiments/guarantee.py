"""``python -m campaigns.experiments.guarantee RESULTS_DIR``: the chance-constraint guarantee on a
campaign.

Per Table III state: the share of 10 Hz samples outside the box, its one-sided
Clopper-Pearson upper bound (samples pooled), runs with any sample outside and the bound with
runs as the unit, the worst run, the split by guidance phase and by what served the loop
step, and a verdict against epsilon (:mod:`campaigns.experiments.violations`). Writes the figure
of the
per-run shares to ``RESULTS_DIR/figures/guarantee.png`` (``--figure`` elsewhere,
``--no-figure`` none); prints a table, or the JSON with ``--json``.

Exit status: 0 done (whatever the verdicts), 2 bad input (one line on stderr).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from campaigns.cli import RaisingParser, UsageError
from campaigns.experiments.violations import DEFAULT_CONFIDENCE, GuaranteeInputError

__all__ = ["main", "build_parser"]

PROG = "campaigns.experiments.guarantee"


def _fraction(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number in (0, 1), got {text!r}") from None
    if not (0.0 < value < 1.0):
        raise argparse.ArgumentTypeError(f"expected a number in (0, 1), got {text}")
    return value


def build_parser() -> argparse.ArgumentParser:
    p = RaisingParser(prog=f"python -m {PROG}", description=__doc__.split("\n\n")[0])
    p.add_argument("results_dir", metavar="RESULTS_DIR",
                   help="campaign folder written by python -m campaigns.run")
    p.add_argument("--json", action="store_true", help="print the JSON record")
    p.add_argument("--confidence", type=_fraction, default=DEFAULT_CONFIDENCE,
                   help=f"of the one-sided Clopper-Pearson bounds (default {DEFAULT_CONFIDENCE})")
    p.add_argument("--epsilon", type=_fraction, default=None,
                   help="admissible violation probability (default: the design's, 0.05)")
    p.add_argument("--figure", metavar="PNG", default=None,
                   help="where to draw the per-run shares "
                        "(default RESULTS_DIR/figures/guarantee.png)")
    p.add_argument("--no-figure", action="store_true", help="draw no figure")
    return p


def main(argv: list[str] | None = None) -> int:
    """Run the CLI; returns the exit status."""
    from campaigns.experiments.violations import (check_guarantee, format_guarantee,
                                                  load_campaign_runs)

    try:
        args = build_parser().parse_args(argv)
        if args.figure is not None and args.no_figure:
            raise UsageError("give --figure or --no-figure, not both")
        result = check_guarantee(load_campaign_runs(args.results_dir), args.confidence,
                                 args.epsilon)
    except (UsageError, GuaranteeInputError) as exc:
        print(f"{PROG}: error: {' '.join(str(exc).split())}", file=sys.stderr)
        return 2
    if not args.no_figure:
        from campaigns.figures import guarantee_figure

        figure = (Path(args.figure) if args.figure is not None
                  else Path(args.results_dir) / "figures" / "guarantee.png")
        print(f"{PROG}: wrote {guarantee_figure(result, figure)}", file=sys.stderr)
    if args.json:
        print(json.dumps(result, indent=1))
    else:
        print(format_guarantee(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())
