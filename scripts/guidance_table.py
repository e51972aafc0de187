#!/usr/bin/env python3
"""The guidance comparisons of several missions as two markdown tables.

    python scripts/guidance_table.py /tmp/g13/paddy /tmp/g13/landslide /tmp/g13/urban

Each folder is the ``--out`` of ``python -m campaigns.experiments.compare_guidance``; its
``guidance.json`` rows are printed in one table with the mission's name (from the
campaigns' ``campaign.toml``), then, per metric and mission, the law with the lowest value
at each wind level and how many times lower it is than the runner-up
(:func:`campaigns.experiments.guidance_comparison.best_by_metric`). Bad input exits 2 with one line.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path


from campaigns.cli import RaisingParser, UsageError
from campaigns.tables import markdown_header, markdown_row

PROG = "guidance_table"


def load(folder: Path) -> tuple[str, list[dict]]:
    """The mission's name and the rows of ``folder/guidance.json``."""
    from campaigns.settings import SettingsError, load_campaign

    path = folder / "guidance.json"
    try:
        rows = json.loads(path.read_text())
    except OSError:
        raise UsageError(f"{path}: no such file (a campaigns.experiments.compare_guidance "
                         "--out folder?)"
                         ) from None
    except json.JSONDecodeError as exc:
        raise UsageError(f"{path}: not JSON ({exc})") from None
    if not isinstance(rows, list) or not rows:
        raise UsageError(f"{path}: expected a list of rows")
    tomls = sorted(folder.glob("*/campaign.toml"))
    try:
        name = load_campaign(tomls[0]).scenario if tomls else folder.name
    except SettingsError as exc:
        raise UsageError(str(exc)) from None
    return name, rows


def tables(missions: list[tuple[str, list[dict]]]) -> str:
    """The rows of every mission, then the lowest law per metric (module docstring)."""
    from campaigns.experiments.guidance_comparison import (BEST_METRICS, ROW_HEADER,
                                                           best_by_metric, row_cells)

    lines = markdown_header(("mission", *ROW_HEADER))
    for name, rows in missions:
        lines += [markdown_row([name, *row_cells(r)]) for r in rows]
    head = ["lowest law (runner-up / lowest)"]
    for name, rows in missions:
        winds = "/".join(f"{w:g}" for w in dict.fromkeys(r["wind_mps"] for r in rows))
        head.append(f"{name}, {winds} m/s")
    lines += ["", *markdown_header(head)]
    best = [best_by_metric(rows) for _, rows in missions]
    for key, label, unit, _ in BEST_METRICS:
        cells = [f"{label} [{unit}]"]
        for entries in best:
            parts = []
            for b in (e for e in entries if e["metric"] == key):
                if b["next"] is None:
                    parts.append("all equal")
                else:
                    ratio = "" if b["ratio"] is None else f" x{b['ratio']:.2f}"
                    parts.append(f"{b['best']}{ratio}")
            cells.append(", ".join(parts) if parts else "n/a")
        lines.append(markdown_row(cells))
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    p = RaisingParser(prog=PROG, description=__doc__.split("\n\n")[0])
    p.add_argument("folders", nargs="+", type=Path,
                   help="campaigns.experiments.compare_guidance --out folders")
    try:
        args = p.parse_args(argv)
        missions = [load(folder) for folder in args.folders]
    except UsageError as exc:
        print(f"{PROG}: error: {' '.join(str(exc).split())}", file=sys.stderr)
        return 2
    sys.stdout.write(tables(missions))
    return 0


if __name__ == "__main__":
    sys.exit(main())
