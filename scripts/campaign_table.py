#!/usr/bin/env python3
"""The autopilot's campaign figures, one markdown row per campaign folder.

    python scripts/campaign_table.py results/landslide-smpc-... results/paddy-smpc-... [--json]

Reads each folder's ``summary.json`` (written by ``python -m campaigns.run``) and prints, per
campaign: loop steps by kind (hard QP, soft QP, feedback) per loop, the share of steps whose
reference the governor moved, the Table III states outside their box (pooled over all
samples and in the worst run), u / h / phi against the guidance's own references, altitude
error RMS (worst run), CTE RMS on straights (mean), extra heading turns (median), battery
used (mean), mission time (mean), the autopilot step's wall time (median and p99 of the runs'
medians and p99s) and the real-time factor. Bad input exits 2 with one line.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path


from campaigns.cli import RaisingParser, UsageError
from campaigns.tables import markdown_table, number, percent

STATES = ("du_mps", "dalpha_rad", "dtheta_rad", "dq_radps", "dh_m", "dv_mps", "dp_radps",
          "dr_radps", "dphi_rad")


def row(folder: Path) -> dict:
    """The figures of one campaign folder (raises UsageError for a folder without summary)."""
    path = folder / "summary.json"
    try:
        summary = json.loads(path.read_text())
    except OSError:
        raise UsageError(f"{path}: no campaign summary (run python -m campaigns.run first)")
    except json.JSONDecodeError as exc:
        raise UsageError(f"{path}: not JSON ({exc})")
    agg = summary["aggregate"]
    runs = [r for r in summary["runs"] if r.get("status") == "completed"]

    def stat(name, key):
        return (agg.get(name) or {}).get(key)

    return {
        "scenario": summary["scenario"], "runs": agg["runs"], "completed": agg["completed"],
        "loop_step_shares": agg.get("loop_step_shares"),
        "governed_share": agg.get("governed_share"),
        "violation_pooled": agg["violation_fraction"],
        "violation_worst_run": agg["violation_fraction_max"],
        "reference_violation_pooled": agg.get("reference_violation_fraction"),
        "reference_violation_worst_run": agg.get("reference_violation_fraction_max"),
        "altitude_error_rms_worst_m": stat("altitude_error_rms_m", "max"),
        "cte_rms_mean_m": stat("cte_rms_m", "mean"),
        "extra_heading_turns_median": stat("extra_heading_turns", "median"),
        "extra_in_turns_median": stat("extra_heading_turns_in_turns", "median"),
        "straight_wander_median": stat("straight_heading_wander_turns", "median"),
        "track_hold_wander_median": stat("straight_track_hold_wander_turns", "median"),
        "battery_used_mean_pct": stat("battery_used_pct", "mean"),
        "mission_time_mean_s": stat("sim_time_s", "mean"),
        "step_median_ms": stat("step_median_ms", "median"),
        "step_p99_ms": stat("step_p99_ms", "median"),
        "real_time_factor_median": stat("real_time_factor", "median"),
        "worst_run_by_h": max(runs, key=lambda r: r["violation_fraction"]["dh_m"])["index"]
        if runs else None,
    }


#: The table's header (:func:`markdown`).
HEADER = ("mission", "runs", "hard / soft / feedback, long. %", "hard / soft / feedback, lat. %",
          "governed long. / lat. %", "worst state outside box, pooled / worst run %",
          "u / h / phi vs guidance refs, pooled % (worst run)", "h error RMS, worst run",
          "CTE RMS mean",
          "extra turns (in turns + straight wander; a track-holder's wander), median",
          "battery used", "mission time", "step median / p99 ms", "real-time factor")


def _pct(x) -> str:
    return percent(x, ".1f", missing="-")


def _f(x, fmt: str) -> str:
    return number(x, fmt, missing="-")


def _cells(r: dict) -> list[str]:
    """The row of one campaign (:data:`HEADER`)."""
    sh = r["loop_step_shares"] or {}

    def kinds(loop):
        s = sh.get(loop) or {}
        return " / ".join(_pct(s.get(k)) for k in ("hard", "soft", "feedback"))
    gov = r["governed_share"] or {}
    pooled, worst = r["violation_pooled"], r["violation_worst_run"]
    name = max(STATES, key=lambda k: worst[k] or 0.0)
    ref, refw = r["reference_violation_pooled"] or {}, r["reference_violation_worst_run"] or {}
    refs = " / ".join(f"{_pct(ref.get(k))} ({_pct(refw.get(k))})" for k in ("u", "h", "phi"))
    return [
        f"{r['scenario']}", f"{r['completed']}/{r['runs']}", kinds('longitudinal'),
        kinds('lateral'),
        f"{_pct(gov.get('longitudinal'))} / {_pct(gov.get('lateral'))}",
        f"{name} {_pct(pooled[name])} / {_pct(worst[name])}", refs,
        f"{_f(r['altitude_error_rms_worst_m'], '.2f')} m", f"{_f(r['cte_rms_mean_m'], '.2f')} m",
        f"{_f(r['extra_heading_turns_median'], '.2f')} "
        f"({_f(r.get('extra_in_turns_median'), '.2f')} + "
        f"{_f(r.get('straight_wander_median'), '.2f')}; "
        f"{_f(r.get('track_hold_wander_median'), '.2f')})",
        f"{_f(r['battery_used_mean_pct'], '.1f')} %", f"{_f(r['mission_time_mean_s'], '.0f')} s",
        f"{_f(r['step_median_ms'], '.2f')} / {_f(r['step_p99_ms'], '.2f')}",
        _f(r['real_time_factor_median'], '.0f')]


def markdown(rows: list[dict]) -> str:
    return markdown_table(HEADER, (_cells(r) for r in rows))


def main(argv: list[str] | None = None) -> int:
    parser = RaisingParser(prog="campaign_table", description=__doc__.splitlines()[0])
    parser.add_argument("folders", nargs="+", type=Path, help="campaign result folders")
    parser.add_argument("--json", action="store_true", help="print the rows as JSON")
    try:
        args = parser.parse_args(argv)
        rows = [row(folder) for folder in args.folders]
    except UsageError as exc:
        sys.stderr.write(f"campaign_table: {exc}\n")
        return 2
    print(json.dumps(rows, indent=1) if args.json else markdown(rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
