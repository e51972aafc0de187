"""``python scripts/write_missions.py [--out DIR]``: write the paper's three missions
(:func:`guidance.patterns.paper_mission`) as ``landslide.plan``, ``paddy.plan`` and
``urban.plan`` (default: ``campaigns/``, the files the campaigns fly). Exit status 2 and one
line for a bad ``--out``."""

from __future__ import annotations

import sys
from pathlib import Path

from campaigns.cli import OneLineParser, fail
from guidance.mission_files import write_plan
from guidance.patterns import MISSION_NAMES, paper_mission

PROG = "write_missions.py"


def main(argv: list[str] | None = None) -> int:
    """Write the three missions; returns the exit status."""
    parser = OneLineParser(prog=PROG, description="Write the paper's three missions.")
    parser.add_argument("--out", type=Path,
                        default=Path(__file__).resolve().parent.parent / "campaigns",
                        help="folder for landslide.plan, paddy.plan, urban.plan")
    args = parser.parse_args(argv)
    if not args.out.is_dir():
        fail(f"{PROG}: error: --out {args.out}: not a folder")
    for name in MISSION_NAMES:
        mission = paper_mission(name)
        path = write_plan(mission, args.out / f"{name}.plan")
        print(f"{path}: {len(mission.waypoints)} waypoints, {mission.path_length_m:.0f} m")
    return 0


if __name__ == "__main__":
    sys.exit(main())
