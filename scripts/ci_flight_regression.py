"""CI flight-regression check: fly the reference campaigns again and compare.

For every reference campaign in ``tests/reference/<name>/`` (see
``scripts/reference_flights.py``), fly ``python -m campaigns.run --config`` with the
reference's own settings (its mission file taken from ``tests/reference/missions/``) into a
temporary folder, then compare with ``python -m campaigns.compare REF NEW`` and the default
tolerances (``campaigns/compare/tolerances.toml``) or ``--tolerances FILE``. Prints each
comparison's table and a last line with the verdict per mission.

Exit status: 0 every mission within tolerance, 1 some mission out of tolerance (a run that
failed in flight counts: its status differs), 2 bad input (no references, a reference that
cannot be read or flown at all, bad option). With ``--report DIR`` each comparison also
writes ``DIR/<name>/report.md`` and overlay figures; ``--keep DIR`` keeps the campaigns
flown.

Usage::

    python scripts/ci_flight_regression.py [--only paddy] [--workers 2] [--report DIR]
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

from campaigns.compare import cli as compare
from reference_flights import (REFERENCE_DIR, fly_campaign, reference_folders,
                               settings_for_checkout, write_config)
from campaigns.settings import SettingsError

PROG = "ci_flight_regression.py"


from campaigns.cli import RaisingParser as _Parser
from campaigns.cli import UsageError  # noqa: F401 - raised for bad input, exit 2


def _parse(argv):
    p = _Parser(prog=PROG, description=__doc__.split("\n\n")[0])
    p.add_argument("--references", metavar="DIR", default=str(REFERENCE_DIR),
                   help="reference folder (default tests/reference)")
    p.add_argument("--only", default=None, metavar="NAMES", help="comma-separated missions")
    p.add_argument("--workers", type=int, default=2, help="worker processes per campaign")
    p.add_argument("--tolerances", metavar="FILE", default=None,
                   help="tolerances TOML (default campaigns/compare/tolerances.toml)")
    p.add_argument("--report", metavar="DIR", default=None,
                   help="write DIR/<mission>/report.md and figures")
    p.add_argument("--keep", metavar="DIR", default=None,
                   help="fly into DIR/<mission> and keep it (default: a temporary folder)")
    args = p.parse_args(argv)
    if args.workers < 1:
        raise UsageError(f"--workers: expected an integer >= 1, got {args.workers}")
    root = Path(args.references)
    refs = reference_folders(root)
    if not refs:
        raise UsageError(f"--references {root}: no reference campaigns (folders with a "
                         "campaign.toml)")
    if args.only is not None:
        names = [n.strip() for n in args.only.split(",") if n.strip()]
        by_name = {r.name: r for r in refs}
        bad = [n for n in names if n not in by_name]
        if bad or not names:
            raise UsageError(f"--only: no reference {bad[0] if bad else '(none)'!r} in {root}")
        refs = [by_name[n] for n in names]
    if args.tolerances is not None and not Path(args.tolerances).is_file():
        raise UsageError(f"--tolerances {args.tolerances}: no such file")
    settings = {}
    for ref in refs:
        try:
            settings[ref.name] = settings_for_checkout(ref)
        except SettingsError as exc:
            raise UsageError(f"reference {ref}: {exc}") from None
        if not Path(settings[ref.name].mission_path).is_file():
            raise UsageError(f"reference {ref}: mission {settings[ref.name].mission_path} "
                             "is missing")
    return args, refs, settings


def run(args, refs, settings, work: Path) -> int:
    verdicts, worst = [], 0
    for ref in refs:
        name = ref.name
        out = work / name
        config = write_config(settings[name], work / f"{name}.toml")
        start = time.perf_counter()
        code = fly_campaign(["--config", str(config)], out, workers=args.workers,
                            log_path=work / f"{name}.log")
        flown = time.perf_counter() - start
        if code == 2 or not (out / "summary.json").is_file():
            # the reference could not be flown at all (its settings or mission rejected)
            print(f"{PROG}: {name}: campaigns.run exited {code}:\n"
                  + (work / f"{name}.log").read_text(), file=sys.stderr)
            verdicts.append(f"{name}: campaign did not run (exit {code})")
            worst = 2
            continue
        argv = [str(ref), str(out)]
        if args.tolerances is not None:
            argv += ["--tolerances", args.tolerances]
        if args.report is not None:
            argv += ["--report", str(Path(args.report) / name)]
        print(f"== {name}: flown in {flown:.1f} s (campaigns.run exit {code})", flush=True)
        result = compare.main(argv)
        sys.stdout.flush()
        if result == 2:
            return 2
        verdicts.append(f"{name}: {'PASS' if result == 0 else 'FAIL'}")
        worst = max(worst, result)
    print(f"{PROG}: {('PASS', 'FAIL', 'ERROR')[worst]} ({'; '.join(verdicts)})")
    return worst


def main(argv: list[str] | None = None) -> int:
    try:
        args, refs, settings = _parse(argv)
    except UsageError as exc:
        print(f"{PROG}: error: {exc}", file=sys.stderr)
        return 2
    if args.keep is not None:
        work = Path(args.keep)
        if work.exists() and any(work.iterdir()):
            print(f"{PROG}: error: --keep {work}: exists and is not empty", file=sys.stderr)
            return 2
        work.mkdir(parents=True, exist_ok=True)
        return run(args, refs, settings, work)
    with tempfile.TemporaryDirectory(prefix="flight-regression-") as tmp:
        return run(args, refs, settings, Path(tmp))


if __name__ == "__main__":
    sys.exit(main())
