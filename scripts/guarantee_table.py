#!/usr/bin/env python3
"""The chance-constraint check as markdown tables: campaigns side by side, and the linear check.

    python scripts/guarantee_table.py results/landslide-... results/paddy-... [--validate V.json]

Per campaign folder it reads ``guarantee.json`` (written by ``python -m campaigns.run``; when
missing it is computed at confidence 0.99, :mod:`campaigns.experiments.violations`) and prints
one row per
Table III state: share of samples outside the box, its pooled one-sided Clopper-Pearson upper
bound, runs with a sample outside, verdict; then, for the states with samples outside, the
split by guidance phase and loop-step kind. With ``--validate`` (the JSON of ``python -m
scripts/validate_smpc.py --json``) a third table gives the linear check per premise.
Bad input exits 2 with one line.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path


from campaigns.cli import RaisingParser, UsageError, read_json
from campaigns.tables import markdown_header, markdown_row, percent

PROG = "guarantee_table"
#: The header of the split of the states seen outside the box.
SPLIT_HEADER = ("campaign", "state", "share", "in turns", "on straights", "hard QP", "soft QP",
                "feedback", "worst run (share)", "episodes, mean length")


def _pct(x) -> str:
    return percent(x, ".3f")


def load(folder: Path) -> dict:
    """The campaign's check (``guarantee.json``, or computed)."""
    from campaigns.experiments.violations import (GuaranteeInputError, check_guarantee,
                                                  load_campaign_runs)

    path = folder / "guarantee.json"
    if path.is_file():
        try:
            return json.loads(path.read_text())
        except json.JSONDecodeError as exc:
            raise UsageError(f"{path}: not JSON ({exc})") from None
    try:
        return check_guarantee(load_campaign_runs(folder))
    except GuaranteeInputError as exc:
        raise UsageError(str(exc)) from None


def load_linear_check(path: Path) -> dict:
    """The JSON of ``scripts/validate_smpc.py --json`` at ``path``, or UsageError (one line)."""
    result = read_json(path)
    if not all(k in result for k in ("iid", "fixed")):
        raise UsageError(f"{path}: not the JSON of scripts/validate_smpc.py")
    return result


def campaign_tables(results: list[dict]) -> str:
    """States as rows, campaigns as columns; then the splits of the states seen outside."""
    names = list(results[0]["states"])
    head = ["state (box); share % / pooled bound % / runs outside / verdict"] + [
        f"{r.get('scenario') or r['campaign']}, {r['runs']} runs, {r['samples']} samples"
        for r in results]
    lines = markdown_header(head)
    for name in names:
        cells = [f"{name} (±{results[0]['states'][name]['bound']:g})"]
        for r in results:
            e = r["states"][name]
            cells.append(f"{_pct(e['violation_share'])} / {_pct(e['upper_bound'])} / "
                         f"{e['runs_with_violation']} of {e['runs']} / {e['verdict']}")
        lines.append(markdown_row(cells))
    lines.append(markdown_row(["run-unit bound, no run outside"] + [
        _pct(min(e["run_upper_bound"] for e in r["states"].values())) for r in results]))
    split = ["", *markdown_header(SPLIT_HEADER)]
    for r in results:
        for name, e in r["states"].items():
            if not e["violations"]:
                continue
            kinds = e["by_kind"] or {}
            split.append(markdown_row([
                r.get('scenario') or r['campaign'], name, _pct(e['violation_share']),
                _pct(e['by_phase']['turn']['violation_share']),
                _pct(e['by_phase']['straight']['violation_share']),
                *(_pct((kinds.get(k) or {}).get('violation_share'))
                  for k in ("hard", "soft", "feedback")),
                f"{e['worst_run']} ({_pct(e['worst_run_share'])})",
                f"{e['episodes']}, {e['mean_episode_s']:.2f} s"]))
    return "\n".join(lines + (split if len(split) > 3 else []))


def linear_table(result: dict) -> str:
    """States as rows: per premise the closed loop's and the prediction's worst-step share
    and bound, the largest |dx| / box; then the infeasible shares."""
    head = ["state", "iid closed loop", "iid prediction", "fixed closed loop",
            "fixed prediction", "largest \\|dx\\| / box (iid, fixed)"]
    lines = markdown_header(head)
    for name in result["iid"]["states"]:
        cells = [name]
        for premise in ("iid", "fixed"):
            for e in (result[premise]["states"][name],
                      result[premise]["prediction"]["states"][name]):
                cells.append(f"{_pct(e['violation_share'])} / {_pct(e['upper_bound'])}")
        cells.append(f"{result['iid']['states'][name]['max_abs_over_bound']:.3f}, "
                     f"{result['fixed']['states'][name]['max_abs_over_bound']:.3f}")
        lines.append(markdown_row(cells))
    for name in result["iid"]["prediction"]["inputs"]:
        cells = [f"{name} (input)", ""]
        for premise in ("iid", "fixed"):
            e = result[premise]["prediction"]["inputs"][name]
            cells.append(f"{_pct(e['violation_share'])} / {_pct(e['upper_bound'])}")
            if premise == "iid":
                cells.append("")
        cells.append("")
        lines.append(markdown_row(cells))
    for premise in ("iid", "fixed"):
        inf = result[premise]["infeasible"]
        lines.append(markdown_row([f"hard QP not solved, {premise}", "; ".join(
            f"{loop} {v['infeasible']} of {v['steps']} steps ({_pct(v['infeasible_share'])} %, "
            f"bound {_pct(v['upper_bound'])} %), in {v['runs_with_infeasible']} of "
            f"{result[premise]['runs']} runs" for loop, v in inf.items())])
                     + " |" * 4)  # the other four columns empty
    return "\n".join(lines)


def main(argv=None) -> int:
    p = RaisingParser(prog=PROG, description=__doc__.splitlines()[0])
    p.add_argument("folders", nargs="*", type=Path, help="campaign folders")
    p.add_argument("--validate", type=Path, default=None,
                   help="JSON of python scripts/validate_smpc.py --json")
    try:
        args = p.parse_args(argv)
        if not args.folders and args.validate is None:
            raise UsageError("give campaign folders, --validate JSON, or both")
        results = [load(folder) for folder in args.folders]
        linear = None
        if args.validate is not None:
            linear = load_linear_check(args.validate)
    except UsageError as exc:
        print(f"{PROG}: error: {' '.join(str(exc).split())}", file=sys.stderr)
        return 2
    if results:
        print(campaign_tables(results))
    if linear is not None:
        print(("\n" if results else "") + linear_table(linear))
    return 0


if __name__ == "__main__":
    sys.exit(main())
