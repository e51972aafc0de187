"""Rebuild the flight-regression references in ``tests/reference`` (on purpose only).

For each mission (``--only`` to pick some): write ``tests/reference/missions/<name>_short.plan``
from ``campaigns/<name>.plan``, fly the reference campaign twice
(``python -m campaigns.run <plan> --runs 2 --seed 7 --wind-direction <mission's>``), check
with ``campaigns.compare`` that the two are identical (every difference exactly 0; wall-clock
columns excluded), and only then replace ``tests/reference/<name>/`` with the first one, its
CSVs cut to the reference columns (see ``scripts/reference_flights.py``).

Regenerate when a change is *meant* to change how the aircraft flies (aircraft model,
guidance, autopilot, SIL loop, missions) and ``scripts/ci_flight_regression.py`` shows the
difference you expected; commit the new references with that change and say why.

Exit status: 0 references written, 1 a campaign failed or was not reproduced (nothing
replaced for that mission), 2 bad input.

Usage::

    python scripts/regenerate_references.py [--only landslide,paddy] [--workers 2]
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import tempfile
from pathlib import Path

from campaigns.compare.comparison import compare_paths, format_table
from reference_flights import (REFERENCE_DIR, SHORT_MISSIONS, fly_campaign,
                               short_mission_argv, store_reference,
                               write_short_mission)
from campaigns.compare.tolerances import Tolerances

PROG = "regenerate_references.py"


from campaigns.cli import RaisingParser as _Parser
from campaigns.cli import UsageError  # noqa: F401 - raised for bad input, exit 2


def _parse(argv):
    p = _Parser(prog=PROG, description=__doc__.split("\n\n")[0])
    p.add_argument("--only", default=None, metavar="NAMES",
                   help="comma-separated missions (default: all of "
                        + ", ".join(s.reference_name for s in SHORT_MISSIONS) + ")")
    p.add_argument("--workers", type=int, default=2, help="worker processes per campaign")
    p.add_argument("--references", metavar="DIR", default=str(REFERENCE_DIR),
                   help="where to write (default tests/reference)")
    args = p.parse_args(argv)
    known = {s.reference_name: s for s in SHORT_MISSIONS}
    if args.only is None:
        chosen = list(SHORT_MISSIONS)
    else:
        names = [n.strip() for n in args.only.split(",") if n.strip()]
        bad = [n for n in names if n not in known]
        if bad or not names:
            raise UsageError(f"--only: unknown mission {bad[0] if bad else '(none)'!r}, "
                             f"expected some of {', '.join(known)}")
        chosen = [known[n] for n in names]
    if args.workers < 1:
        raise UsageError(f"--workers: expected an integer >= 1, got {args.workers}")
    return args, chosen


def main(argv: list[str] | None = None) -> int:
    try:
        args, chosen = _parse(argv)
    except UsageError as exc:
        print(f"{PROG}: error: {exc}", file=sys.stderr)
        return 2
    root = Path(args.references)
    zero = Tolerances(**{f.name: 0.0 for f in dataclasses.fields(Tolerances)})
    status = 0
    with tempfile.TemporaryDirectory(prefix="references-") as tmp:
        tmp = Path(tmp)
        for short in chosen:
            plan = write_short_mission(short, root / "missions")
            flown, ok = [], True
            for attempt in ("a", "b"):
                out = tmp / f"{short.reference_name}-{attempt}"
                code = fly_campaign(short_mission_argv(short, plan), out,
                                    workers=args.workers)
                flown.append(out)
                if code != 0:
                    print(f"{PROG}: {short.reference_name}: campaign exited {code}; "
                          "reference kept", file=sys.stderr)
                    status, ok = 1, False
                    break
            if not ok:
                continue
            comparison = compare_paths(flown[0], flown[1], zero)
            if not comparison.passed:
                print(format_table(comparison))
                print(f"{PROG}: {short.reference_name}: two flights of one seed differ: not "
                      "deterministic, reference kept", file=sys.stderr)
                status = 1
                continue
            dest = store_reference(flown[0], root / short.reference_name)
            size = sum(p.stat().st_size for p in dest.rglob("*") if p.is_file())
            print(f"{PROG}: {short.reference_name}: reproduced bit for bit; wrote {dest} "
                  f"({size / 1024:.0f} KiB)", file=sys.stderr)
    return status


if __name__ == "__main__":
    sys.exit(main())
