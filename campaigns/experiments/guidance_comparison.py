"""The three lateral guidance laws side by side: same plant, autopilot, mission and draws.

For a mission, each law of :data:`guidance.laws.GUIDANCE_LAWS` (the paper's waypoint
guidance, ArduPlane's L1, PX4's NPFG) is flown at each wind level as one Monte Carlo
campaign of ``runs`` runs (:func:`campaigns.runner.run_campaign`, written to
``OUT/<law>-<wind>mps/`` like any campaign, resumable). Every campaign has the same seed,
so run ``i`` has the same mass, speed and inertia factors and the same turbulence seed in
every law and at every wind level (:mod:`campaigns.montecarlo`); the wind is not drawn but
fixed at the level, toward the mission's direction (``wind_draw = "fixed"``).

One row per (law, wind level), from the run records and logs on disk:

* ``runs``, ``completed``: runs flown and runs that completed the mission (a run that
  could not is listed under ``failed`` with the reason its record gives);
* ``cte_rms_m``: RMS of the cross-track error over the straight-phase samples of all
  completed runs, pooled, ``sqrt(sum cte**2 / n)``; ``cte_max_m`` its largest ``|cte|``;
* ``overshoot_m``: per run, the farthest the aircraft went past the line of a leg it
  turned onto (:func:`turn_overshoots_m`), the largest over the run's turns, averaged over
  the completed runs;
* ``mission_time_s``, ``battery_used_pct``: means over the completed runs;
* ``fallback_share``: the share of the autopilot's loop steps (both loops, all completed
  runs) served by the soft QP or the linear feedback instead of the hard QP.

Each law's phases (hence which samples are "straight") are its own: the paper's straight
phase starts when its planned turn is over, L1's and NPFG's when the ground course is
within 10 deg of the leg's (:mod:`guidance.path_following.follower`).
"""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import numpy as np

from aircraft.model import NOMINAL_AIRSPEED_MPS
from campaigns.sil.flight_log import atomic_write_text, read_log
from campaigns.sil.loop_steps import pooled
from campaigns.metrics import STRAIGHT_PHASE
from campaigns.records import COMPLETED, read_record, run_paths
from campaigns.settings import CampaignSettings
from campaigns.tables import markdown_header, markdown_row, number, percent
from guidance.laws import GUIDANCE_LAWS

__all__ = ["BEST_METRICS", "ROW_HEADER", "ROW_KEYS", "WIND_LEVELS_MPS", "best_by_metric",
           "campaign_folder", "comparison_settings", "guidance_row", "guidance_table",
           "row_cells", "run_comparison", "tracks_figure", "turn_overshoots_m", "MIN_TURN_DEG"]

#: Default wind levels, m/s (8 m/s is 60 % of the 13.5 m/s cruise airspeed).
WIND_LEVELS_MPS: tuple[float, ...] = (1.0, 5.0, 8.0)
#: Keys of a row of ``guidance.json``, in order (``failed`` follows them).
ROW_KEYS = ("law", "wind_mps", "runs", "completed", "cte_rms_m", "cte_max_m", "overshoot_m",
            "mission_time_s", "battery_used_pct", "fallback_share")
#: A change of leg counts as a turn (for the overshoot) from this change of course, deg.
MIN_TURN_DEG = 30.0
#: Colours of the laws in the figure.
LAW_COLORS = {"paper": "tab:red", "l1": "tab:blue", "npfg": "tab:green"}


def comparison_settings(base: CampaignSettings, law: str, wind_mps: float) -> CampaignSettings:
    """``base`` flown with ``law`` in a fixed wind of ``wind_mps`` toward its direction."""
    return dataclasses.replace(base, guidance=law, wind_max_mps=float(wind_mps),
                               wind_draw="fixed")


def campaign_folder(out_dir: str | Path, law: str, wind_mps: float) -> Path:
    """``OUT/<law>-<wind>mps``, e.g. ``OUT/npfg-8mps``."""
    return Path(out_dir) / f"{law}-{wind_mps:g}mps"


def _wrap_deg(angle: float) -> float:
    return (angle + 180.0) % 360.0 - 180.0


def _leg_courses_deg(points: list[tuple[float, float]]) -> list[float]:
    """Course of leg ``i`` (waypoint ``i`` to ``i + 1``), deg."""
    return [math.degrees(math.atan2(b[1] - a[1], b[0] - a[0]))
            for a, b in zip(points[:-1], points[1:])]


def turn_overshoots_m(log, points: list[tuple[float, float]],
                      min_turn_deg: float = MIN_TURN_DEG) -> list[float]:
    """How far past the line of each leg turned onto the aircraft went, m, one per turn.

    The log's ``leg_index`` and ``cte_m`` (the cross-track error from the line of that leg,
    positive right) split the flight into blocks of one leg each. A block whose leg's
    course differs by ``min_turn_deg`` or more from the block's before it is a turn onto
    that line, from the side ``s0 = sign(cte)`` of its first sample (+1 at 0); its
    overshoot is ``max(0, max(-s0 cte))`` over the block: how far the aircraft crossed to
    the other side. The first block (the flight starts on its line) and the approach
    (leg -1) are not turns.

    Parameters
    ----------
    log : FlightLog
        The run's 10 Hz log.
    points : list of (north_m, east_m)
        The mission's waypoints (leg ``i`` runs from point ``i`` to ``i + 1``).
    min_turn_deg : float, optional
        Smallest change of course counted as a turn, deg.
    """
    legs = np.asarray(log["leg_index"]).astype(int)
    cte = np.asarray(log["cte_m"], dtype=float)
    if legs.size == 0:
        return []
    courses = _leg_courses_deg(points)
    starts = np.flatnonzero(np.diff(legs) != 0) + 1
    bounds = list(zip(starts, list(starts[1:]) + [legs.size]))
    out = []
    for start, stop in bounds:
        leg, before = legs[start], legs[start - 1]
        if leg < 0 or before < 0 or leg >= len(courses) or before >= len(courses):
            continue
        if abs(_wrap_deg(courses[leg] - courses[before])) < min_turn_deg:
            continue
        block = cte[start:stop]
        block = block[np.isfinite(block)]
        if block.size == 0:
            continue
        side = 1.0 if block[0] >= 0.0 else -1.0
        out.append(max(0.0, float(np.max(-side * block))))
    return out


def _mission_points(mission_path: str) -> list[tuple[float, float]]:
    from guidance.mission_files import load_mission

    return [(w.north_m, w.east_m) for w in load_mission(mission_path).waypoints]


def _mean(values: list[float]) -> float | None:
    return float(np.mean(values)) if values else None


def guidance_row(folder: str | Path, settings: CampaignSettings) -> dict:
    """The row of one campaign folder (module docstring), from its records and logs."""
    folder = Path(folder)
    points = _mission_points(settings.mission_path)
    completed, failed = [], []
    straight_cte: list[np.ndarray] = []
    overshoots, times, battery, steps = [], [], [], []
    for index in range(settings.runs):
        csv_path, json_path = run_paths(folder, index)
        record = read_record(json_path)
        if record is None:
            failed.append({"run": index, "reason": "no run record"})
            continue
        if record.get("status") != COMPLETED or not record.get("mission_completed"):
            failed.append({"run": index, "reason": record.get("reason") or record.get(
                "status", "unknown")})
            continue
        log = read_log(csv_path)
        completed.append(index)
        straight = log["phase"] == STRAIGHT_PHASE
        straight_cte.append(np.abs(log["cte_m"][straight]))
        turns = turn_overshoots_m(log, points)
        overshoots.append(max(turns) if turns else 0.0)
        times.append(float(record["sim_time_s"]))
        battery.append(float(record["battery_used_pct"]))
        steps.append(record.get("loop_steps"))
    cte = np.concatenate(straight_cte) if straight_cte else np.zeros(0)
    cte = cte[np.isfinite(cte)]
    counts = pooled(steps)
    total = sum(sum(counts[loop].values()) for loop in counts)
    fallback = sum(counts[loop]["soft"] + counts[loop]["feedback"] for loop in counts)
    row = {
        "law": settings.guidance,
        "wind_mps": settings.wind_max_mps,
        "runs": settings.runs,
        "completed": len(completed),
        "cte_rms_m": float(np.sqrt(np.mean(cte ** 2))) if cte.size else None,
        "cte_max_m": float(np.max(cte)) if cte.size else None,
        "overshoot_m": _mean(overshoots),
        "mission_time_s": _mean(times),
        "battery_used_pct": _mean(battery),
        "fallback_share": fallback / total if total else None,
        "failed": failed,
    }
    return row


def run_comparison(base: CampaignSettings, out_dir: str | Path, *,
                   laws: tuple[str, ...] = GUIDANCE_LAWS,
                   winds_mps: tuple[float, ...] = WIND_LEVELS_MPS, workers: int = 0,
                   log=None) -> list[dict]:
    """Fly every (law, wind) campaign not yet complete in ``out_dir`` and return the rows
    (also written as ``guidance.json`` and ``guidance.md``).

    Parameters
    ----------
    base : CampaignSettings
        Mission, runs, seed, uncertainty, turbulence, controller (its ``guidance`` and
        wind intensity are replaced per campaign).
    out_dir : path
        Output folder.
    laws, winds_mps : tuple
        What to fly.
    workers : int
        Processes per campaign (0: all cores; 1: in this process).
    log : callable, optional
        Called with one line of text before each campaign (progress).
    """
    from campaigns.runner import run_campaign

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    rows = []
    total = len(laws) * len(winds_mps)
    for number, (wind, law) in enumerate(((w, g) for w in winds_mps for g in laws), 1):
        settings = comparison_settings(base, law, wind)
        folder = campaign_folder(out_dir, law, wind)
        if log is not None:
            log(f"[{number}/{total}] {law} in {wind:g} m/s: {settings.runs} runs -> {folder}")
        folder.mkdir(parents=True, exist_ok=True)
        atomic_write_text(folder / "campaign.toml", settings.to_toml())
        run_campaign(settings, folder, workers=workers)
        rows.append(guidance_row(folder, settings))
    write_rows(rows, out_dir, base)
    return rows


def write_rows(rows: list[dict], out_dir: str | Path, base: CampaignSettings) -> None:
    """``guidance.json`` (the rows, NaN-free) and ``guidance.md`` (:func:`guidance_table`)."""
    out_dir = Path(out_dir)
    atomic_write_text(out_dir / "guidance.json", json.dumps(rows, indent=1) + "\n")
    atomic_write_text(out_dir / "guidance.md", guidance_table(rows, base))


#: The header of the table's rows (:func:`guidance_table`), one per law and wind.
ROW_HEADER = ("law", "wind [m/s]", "runs completed", "CTE RMS on straights [m]", "CTE max [m]",
              "overshoot [m]", "mission time [s]", "battery used [%]", "fallback share [%]")
#: The metrics compared for the best law, all lower-is-better: (key, label, unit, scale).
BEST_METRICS = (("cte_rms_m", "CTE RMS on straights", "m", 1.0),
                ("cte_max_m", "CTE max on straights", "m", 1.0),
                ("overshoot_m", "overshoot", "m", 1.0),
                ("mission_time_s", "mission time", "s", 1.0),
                ("battery_used_pct", "battery used", "%", 1.0),
                ("fallback_share", "fallback share", "%", 100.0))


def best_by_metric(rows: list[dict]) -> list[dict]:
    """Per metric of :data:`BEST_METRICS` and wind level, the law with the lowest value and
    the runner-up: ``{"metric", "wind_mps", "best", "value", "next", "next_value",
    "margin", "ratio"}`` (values scaled as printed; ``margin = next_value - value``,
    ``ratio = next_value / value``, None when ``value`` is 0). Laws tied at the lowest
    value are all named in ``best`` (``"l1 = npfg"``); ``next`` is None when every law ties.
    Laws without a value (no completed run) are left out; a metric with fewer than two
    laws is skipped."""
    out = []
    winds = list(dict.fromkeys(row["wind_mps"] for row in rows))
    for key, _, _, scale in BEST_METRICS:
        for wind in winds:
            ranked = sorted((row[key] * scale, row["law"]) for row in rows
                            if row["wind_mps"] == wind and row[key] is not None)
            if len(ranked) < 2:
                continue
            value = ranked[0][0]
            best = [law for v, law in ranked if v == value]
            rest = [(v, law) for v, law in ranked if v != value]
            after, runner = rest[0] if rest else (None, None)
            out.append({"metric": key, "wind_mps": wind, "best": " = ".join(best),
                        "value": value, "next": runner, "next_value": after,
                        "margin": None if after is None else after - value,
                        "ratio": after / value if after is not None and value > 0 else None})
    return out


def row_cells(row: dict) -> list[str]:
    """The cells of one row (one law at one wind) under :data:`ROW_HEADER`."""
    return [row['law'], f"{row['wind_mps']:g}", f"{row['completed']}/{row['runs']}",
            number(row['cte_rms_m'], '.2f'), number(row['cte_max_m'], '.1f'),
            number(row['overshoot_m'], '.1f'), number(row['mission_time_s'], '.0f'),
            number(row['battery_used_pct'], '.1f'), percent(row["fallback_share"], '.2f')]


def guidance_table(rows: list[dict], base: CampaignSettings) -> str:
    """The rows as a markdown table, with a line of the settings they were flown with and
    the reasons of the runs that did not complete."""
    lines = [f"# {base.scenario}: guidance laws side by side",
             "",
             f"{base.controller.upper()} at {base.controller_dt_s:g} s; seed {base.seed}; "
             f"mass, speed and inertia x [{1 - base.uncertainty:g}, {1 + base.uncertainty:g}]; "
             f"wind fixed at each level toward {base.wind_to_deg:g} deg; Dryden W20 "
             f"{base.turbulence_w20_mps:g} m/s.",
             "",
             *markdown_header(ROW_HEADER)]
    lines += [markdown_row(row_cells(row)) for row in rows]
    labels = {key: (label, unit) for key, label, unit, _ in BEST_METRICS}
    best = best_by_metric(rows)
    if best:
        lines += ["", *markdown_header(("lowest", "wind [m/s]", "law", "value", "next",
                                        "its value", "margin"))]
        for b in best:
            label, unit = labels[b["metric"]]
            ratio = "" if b["ratio"] is None else f" (x{b['ratio']:.2f})"
            runner = ("| all equal | | " if b["next"] is None else
                      f"| {b['next']} | {b['next_value']:.2f} | {b['margin']:.2f}{ratio} ")
            lines.append(f"| {label} [{unit}] | {b['wind_mps']:g} | {b['best']} "
                         f"| {b['value']:.2f} {runner}|")
    failures = [(row, f) for row in rows for f in row.get("failed", [])]
    if failures:
        lines += ["", "Runs that did not complete:", ""]
        lines += [f"- {row['law']}, {row['wind_mps']:g} m/s, run {f['run']}: {f['reason']}"
                  for row, f in failures]
    return "\n".join(lines) + "\n"


def _zoom_center(points: list[tuple[float, float]], turn_diameter_m: float
                 ) -> tuple[str, tuple[float, float], tuple[int, int]]:
    """What the figure zooms on: its label, centre ``(north, east)`` and the targets
    (first, last) whose part of a track it shows. The middle of the first leg shorter than
    a turn diameter between two others (a lane end: the row toward it, the short leg and
    the next row), else the first corner of 45 deg or more, else the second waypoint."""
    courses = _leg_courses_deg(points)
    for k in range(1, len(points) - 2):
        if math.dist(points[k], points[k + 1]) < turn_diameter_m:
            middle = (0.5 * (points[k][0] + points[k + 1][0]),
                      0.5 * (points[k][1] + points[k + 1][1]))
            return f"lane end, waypoints {k} and {k + 1}", middle, (k, k + 2)
    for k in range(1, len(points) - 1):
        if abs(_wrap_deg(courses[k] - courses[k - 1])) >= 45.0:
            return f"corner at waypoint {k}", points[k], (k, k + 1)
    return "waypoint 1", points[1], (1, 2)


def _around_switch(log, target: int, before_s: float = 5.0, after_s: float = 20.0):
    """Rows of ``log`` from ``before_s`` before waypoint ``target`` was reached to
    ``after_s`` after (a boolean mask; empty when it never was)."""
    time_s, active = log["time_s"], log["active_waypoint"]
    reached = np.flatnonzero(active > target)
    if reached.size == 0:
        return np.zeros(len(log), dtype=bool)
    t0 = time_s[reached[0]]
    return (time_s >= t0 - before_s) & (time_s <= t0 + after_s)


def tracks_figure(out_dir: str | Path, base: CampaignSettings, laws: tuple[str, ...],
                  winds_mps: tuple[float, ...], path: str | Path | None = None,
                  zoom_margin_m: float = 10.0) -> Path:
    """``OUT/tracks.png``: per wind level (columns) every run's track of each law over the
    planned path (top), and run 0 of each law through one lane end or corner (bottom: its
    track from 5 s before to 20 s after it reached the waypoint there, framed with
    ``zoom_margin_m`` around it)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from campaigns.figures import draw_wind_arrow, planned_path
    from campaigns.sil.loop import guidance_settings_for

    out_dir = Path(out_dir)
    path = Path(path) if path is not None else out_dir / "tracks.png"
    north, east = planned_path(base.mission_path)
    points = list(zip(north.tolist(), east.tolist()))
    diameter = 2.0 * guidance_settings_for(NOMINAL_AIRSPEED_MPS,
                                           base.guidance_settings).turn_radius_m
    zoom_label, centre, (first, _) = _zoom_center(points, diameter)
    cols = len(winds_mps)
    fig, axes = plt.subplots(2, cols, figsize=(5.2 * cols, 10.4), squeeze=False)
    for col, wind in enumerate(winds_mps):
        top, bottom = axes[0][col], axes[1][col]
        frame_n, frame_e = [centre[0]], [centre[1]]
        for ax in (top, bottom):
            ax.plot(east, north, "k--", lw=0.9, label="planned path")
            ax.plot(east, north, "ko", ms=2.5)
        for law in laws:
            settings = comparison_settings(base, law, wind)
            folder = campaign_folder(out_dir, law, wind)
            color = LAW_COLORS.get(law, "gray")
            drawn = 0
            for index in range(settings.runs):
                csv_path = run_paths(folder, index)[0]
                if not csv_path.is_file():
                    continue
                log = read_log(csv_path)
                if not len(log):
                    continue
                top.plot(log["east_m"], log["north_m"], color=color, lw=0.7, alpha=0.7,
                         label=f"{law} ({settings.runs} runs)" if drawn == 0 else None)
                if index == 0:
                    part = _around_switch(log, first)
                    bottom.plot(log["east_m"][part], log["north_m"][part], color=color,
                                lw=1.4, label=f"{law}, run 0")
                    frame_n += list(log["north_m"][part])
                    frame_e += list(log["east_m"][part])
                drawn += 1
        draw_wind_arrow(top, base.wind_to_deg,
                        f"wind {wind:g} m/s\ntoward {base.wind_to_deg:.0f}°")
        top.set_title(f"{base.scenario}, wind {wind:g} m/s")
        # a square frame around the parts shown
        half = 0.5 * max(np.ptp(frame_n), np.ptp(frame_e)) + zoom_margin_m
        mid_n = 0.5 * (min(frame_n) + max(frame_n))
        mid_e = 0.5 * (min(frame_e) + max(frame_e))
        bottom.set_xlim(mid_e - half, mid_e + half)
        bottom.set_ylim(mid_n - half, mid_n + half)
        bottom.set_title(f"{zoom_label}, wind {wind:g} m/s")
        for ax in (top, bottom):
            ax.set_aspect("equal", adjustable="datalim" if ax is top else "box")
            ax.grid(True, alpha=0.3)
            ax.set_xlabel("east of home [m]")
            ax.set_ylabel("north of home [m]")
            ax.legend(loc="upper right", fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path
