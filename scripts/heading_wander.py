#!/usr/bin/env python3
"""Where the straights' heading wander comes from, per campaign folder, as a markdown table.

    python scripts/heading_wander.py results/urban-... [more folders] [--runs] [--cutoff-hz 0.3]
        [--plot wander.png]

One row per campaign (medians over its completed runs; ``--runs`` adds one row per run): the
heading wander on straights (``straight_heading_wander_turns``), the same sum over the heading
reference and over the ground course, the share of the heading's above ``--cutoff-hz``, the
yaw rate's spectral peak on the straights, the run's extra heading turns recomputed with
1, 2 and 3 s means, and the correlation of the wander per straight
hour with 1 / speed factor (:mod:`campaigns.experiments.heading_wander`). ``--json`` prints
everything. Bad input exits 2 with one line.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from campaigns.cli import RaisingParser, UsageError
from campaigns.tables import markdown_header, markdown_row, number, percent

PROG = "heading_wander"


HEADER = ("campaign", "run", "speed factor", "straight s", "heading wander, turns",
          "reference's", "ground course's", "heading's above cutoff", "yaw-rate peak Hz",
          "extra turns at 1 / 2 / 3 s means", "corr. (wander rate, 1 / speed)")


def _f(x, spec: str) -> str:
    return number(x, spec, nan_missing=True)


def _pct(x) -> str:
    return percent(x, ".0f", unit=" %", nan_missing=True)


def table(results: list, per_run: bool) -> str:
    lines = markdown_header(HEADER)
    for result in results:
        name = result.scenario or "?"
        m = result.median
        lines.append(markdown_row([
            name, f"median of {len(result.runs)}", _f(m['speed_scale'], '.2f'),
            _f(m['straight_s'], '.0f'), _f(m['heading_turns'], '.2f'),
            _f(m['reference_turns'], '.2f'), _f(m['course_turns'], '.2f'),
            _pct(m['above_cutoff_share']), _f(m['lateral_peak_hz'], '.2f'),
            " / ".join(_f(m[f'extra_turns_{t}s_means'], '.2f') for t in (1, 2, 3)),
            _f(result.wander_rate_vs_inverse_speed_correlation, '.2f')]))
        if per_run:
            for r in result.runs:
                lines.append(markdown_row([
                    name, str(r.index), f"{r.speed_scale:.2f}", f"{r.straight_s:.0f}",
                    _f(r.heading_turns, '.2f'), _f(r.reference_turns, '.2f'),
                    _f(r.course_turns, '.2f'), _pct(r.above_cutoff_share),
                    _f(r.lateral_peak_hz, '.2f'),
                    " / ".join(_f(r.extra_turns_by_mean_s[str(t)], '.2f') for t in (1, 2, 3))])
                    + " |")  # no correlation of its own: an empty last cell
    return "\n".join(lines)


def main(argv=None) -> int:
    p = RaisingParser(prog=PROG, description=__doc__.splitlines()[0])
    p.add_argument("folders", nargs="+", type=Path, help="campaign folders")
    p.add_argument("--cutoff-hz", type=float, default=0.3,
                   help="low-pass cutoff for the share above it, Hz (0.3)")
    p.add_argument("--runs", action="store_true", help="one row per run as well")
    p.add_argument("--plot", type=Path, default=None,
                   help="also draw the yaw-rate spectra and the wander per straight hour "
                        "against the speed factor to this PNG")
    p.add_argument("--json", action="store_true")
    try:
        args = p.parse_args(argv)
        if not 0.0 < args.cutoff_hz < 5.0:
            raise UsageError(f"--cutoff-hz: expected 0 < value < 5 (the logs' Nyquist "
                             f"frequency), got {args.cutoff_hz:g}")
        from campaigns.experiments.heading_wander import campaign_wander
        from campaigns.experiments.violations import GuaranteeInputError, load_campaign_runs

        if args.plot is not None and args.plot.suffix.lower() != ".png":
            raise UsageError(f"--plot: expected a .png file, got {args.plot}")
        if args.plot is not None and not args.plot.parent.is_dir():
            raise UsageError(f"--plot: no folder {args.plot.parent}")
        results, loaded = [], []
        for folder in args.folders:
            try:
                runs = load_campaign_runs(folder)
            except GuaranteeInputError as exc:
                raise UsageError(str(exc)) from None
            for record, log in zip(runs.records, runs.logs):
                missing = [c for c in ("psi_rad", "psi_ref_rad", "v_north_mps", "v_east_mps",
                                       "r_radps") if c not in log.columns]
                if missing:
                    raise UsageError(f"{folder}: the log of run {record.get('index')} has no "
                                     f"column {missing[0]}")
            results.append(campaign_wander(runs, args.cutoff_hz))
            loaded.append(runs)
    except UsageError as exc:
        print(f"{PROG}: error: {' '.join(str(exc).split())}", file=sys.stderr)
        return 2
    if args.plot is not None:
        from campaigns.experiments.heading_wander import plot_wander

        plot_wander(list(zip(loaded, results)), args.plot)
    if args.json:
        print(json.dumps([r.to_dict() for r in results]))
    else:
        print(table(results, args.runs))
    return 0


if __name__ == "__main__":
    sys.exit(main())
