"""``python -m campaigns.compare REF NEW``: does NEW fly like REF, within tolerances?

REF and NEW are campaign folders written by ``python -m campaigns.run`` (or two single run
CSVs). Runs are paired by index and seed and compared metric by metric
(:mod:`campaigns.compare.comparison` says which metrics and how; wall-clock columns never).
Tolerances come from ``--tolerances FILE`` (a ``[tolerances]`` table, see
``campaigns/compare/tolerances.toml`` for the defaults and :class:`Tolerances`).

Prints one row per (run, metric) and a verdict. ``--report DIR`` also writes
``DIR/report.md`` and one overlay figure per run pair, ``DIR/run_NNN.png`` (headless).

Exit status: 0 every pair within tolerance, 1 some metric out of tolerance (the rows
marked FAIL name the run and the metric), 2 bad input (missing folder or file, runs that
cannot be paired, mismatched scenario, bad tolerances file): one line on stderr, nothing
written.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from campaigns.cli import RaisingParser, UsageError
from campaigns.compare.comparison import compare_paths, format_table
from campaigns.compare.inputs import CompareInputError
from campaigns.compare.tolerances import Tolerances, load_tolerances
from campaigns.config import SettingsError

__all__ = ["PROG", "build_parser", "main"]

PROG = "campaigns.compare"


def build_parser() -> argparse.ArgumentParser:
    p = RaisingParser(prog=f"python -m {PROG}", description=__doc__.split("\n\n")[0])
    p.add_argument("ref", metavar="REF", help="reference campaign folder (or run CSV)")
    p.add_argument("new", metavar="NEW", help="new campaign folder (or run CSV)")
    p.add_argument("--tolerances", metavar="FILE", default=None,
                   help="TOML with a [tolerances] table (default "
                        "campaigns/compare/tolerances.toml)")
    p.add_argument("--report", metavar="DIR", default=None,
                   help="write DIR/report.md and overlay figures DIR/run_NNN.png")
    return p


def main(argv: list[str] | None = None) -> int:
    """Run the CLI; returns the exit status."""
    try:
        args = build_parser().parse_args(argv)
        tol = (load_tolerances(args.tolerances) if args.tolerances is not None
               else Tolerances.default())
        report = Path(args.report) if args.report is not None else None
        if report is not None and report.exists() and not report.is_dir():
            raise UsageError(f"--report {report}: exists and is not a folder")
        comparison = compare_paths(args.ref, args.new, tol)
    except (UsageError, SettingsError, CompareInputError) as exc:
        print(f"{PROG}: error: {exc}", file=sys.stderr)
        return 2
    print(format_table(comparison))
    if report is not None:
        from campaigns.compare.report import write_report

        for path in write_report(comparison, report):
            print(f"{PROG}: wrote {path}", file=sys.stderr)
    return comparison.exit_code


if __name__ == "__main__":
    sys.exit(main())
