"""Campaign figures like the paper's, drawn headless (Agg) from the run CSVs on disk.

* ``tracks.png``: every run's 2D track (east, north) over the planned path, with the wind
  arrow (the mission's fixed direction) - the paper's Figs. of the three missions.
* ``states.png``: airspeed, altitude and roll-angle deviation from the reference against
  time for all runs, Table III's bounds as red lines - the paper's "variables" figure. Log
  rows whose loop (longitudinal for u and h, lateral for phi) was served by the soft QP are
  marked magenta, by the linear feedback black, on the curves and in one bar per run and
  loop below them; the legend gives each kind's share of all steps of the loop (from the
  summary). Markers and bars show the log rows, each the last step before it: at 0.01 s the
  LQMPC steps ten times per row, and only the shares count every step. Logs written before
  the kind columns get the three panels without marks. With estimated sensing each panel
  also draws, dashed, the EKF's estimate of its worst run (:func:`draw_estimate`).
* ``battery_compute.png``: battery used and computational effort (wall time over simulated
  time, and autopilot time over simulated time) per run as scatter plots.
* ``guarantee.png`` (when ``guarantee.json`` is there, :mod:`campaigns.experiments.violations`): per
  Table III state, each run's share of samples outside the box as bars, with epsilon, the
  pooled share and its Clopper-Pearson upper bound as lines.
"""

from __future__ import annotations

import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.ticker import MaxNLocator  # noqa: E402

from campaigns.sil.flight_log import FlightLog, read_log  # noqa: E402
from campaigns.sil.loop_steps import KIND_CODES  # noqa: E402

from campaigns.records import run_paths  # noqa: E402
from campaigns.settings import LOG_DT_S, CampaignSettings  # noqa: E402

__all__ = ["campaign_figures", "guarantee_figure", "planned_path", "draw_wind_arrow",
           "load_logs", "draw_estimate"]


def planned_path(mission_path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """North and east of the mission's waypoints about home, m."""
    from guidance.mission_files import load_mission

    mission = load_mission(mission_path)
    north = np.array([w.north_m for w in mission.waypoints])
    east = np.array([w.east_m for w in mission.waypoints])
    if getattr(mission, "loop", False):
        north, east = np.append(north, north[0]), np.append(east, east[0])
    return north, east


def load_logs(out_dir: str | Path, runs: int) -> dict[int, FlightLog]:
    """Logs of the runs present on disk with at least one row, by run index."""
    logs = {}
    for index in range(runs):
        path = run_paths(out_dir, index)[0]
        if path.is_file():
            log = read_log(path)
            if len(log):
                logs[index] = log
    return logs


def draw_wind_arrow(ax, wind_to_deg: float, label: str) -> None:
    """An arrow in the lower centre of ``ax`` pointing where the air goes (east right,
    north up), with ``label`` beside it."""
    dx, dy = np.sin(np.radians(wind_to_deg)), np.cos(np.radians(wind_to_deg))
    x0, y0, length = 0.5, 0.1, 0.07
    ax.annotate("", xy=(x0 + length * dx, y0 + length * dy),
                xytext=(x0 - length * dx, y0 - length * dy), xycoords="axes fraction",
                arrowprops=dict(arrowstyle="-|>", color="black", lw=2.5))
    ax.text(x0 + 0.1, y0, label, transform=ax.transAxes, fontsize=8, va="center")


def _tracks(logs, settings, path: Path) -> None:
    north, east = planned_path(settings.mission_path)
    fig, ax = plt.subplots(figsize=(8, 7))
    for i, (index, log) in enumerate(sorted(logs.items())):
        ax.plot(log["east_m"], log["north_m"], color="goldenrod", lw=0.8, alpha=0.8,
                label="flown (runs)" if i == 0 else None)
    ax.plot(east, north, "r-", lw=1.2, label="planned path")
    ax.plot(east, north, "ro", ms=3)
    ax.plot(east[0], north[0], "ks", ms=6, label="first waypoint (start)")
    draw_wind_arrow(ax, settings.wind_to_deg, f"wind toward {settings.wind_to_deg:.0f}°\n"
                                              f"(±{settings.wind_max_mps:g} m/s)")
    ax.set_xlabel("east of home [m]")
    ax.set_ylabel("north of home [m]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper right", fontsize=8)
    ax.set_title(f"{settings.scenario}: {len(logs)} runs, {settings.controller} at "
                 f"{settings.controller_dt_s:g} s")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


#: (state column, reference column, axis label, loop whose kind column marks it, bound):
#: the state against the guidance's (u, h) and the heading loop's (phi) own references, as
#: in the paper's figure, with Table III's bound (the log's ``d*`` columns are deviations from
#: the autopilot's reference trajectory, which approaches these references)
_STATE_PANELS = (("u_mps", "u_ref_mps", "u - u_ref [m/s]", "longitudinal", 2.0),
                 ("h_m", "h_ref_m", "h - h_ref [m]", "longitudinal", 2.0),
                 ("phi_rad", "phi_ref_rad", "phi - phi_ref [rad]", "lateral", 0.1))

#: Log column of each loop's step kind.
_KIND_COLUMNS = {"longitudinal": "loop_long_kind", "lateral": "loop_lat_kind"}

#: How the fallback kinds are drawn on ``states.png``: kind, label, colour, marker style.
_KIND_MARKS = (("soft", "soft QP", "magenta", dict(marker="o", ms=1.2, mew=0)),
               ("feedback", "linear feedback", "black", dict(marker="x", ms=1.8, mew=0.4)))


def _kind_rows(log, loop: str, kind: str) -> np.ndarray:
    """Rows of ``log`` whose ``loop`` was served by ``kind`` (none for a log written before
    the kind columns)."""
    column = _KIND_COLUMNS[loop]
    if column not in log.columns:
        return np.zeros(len(log), dtype=bool)
    return log[column] == KIND_CODES[kind]


def _spans(time_s: np.ndarray, rows: np.ndarray) -> list[tuple[float, float]]:
    """``(start, width)`` of each stretch of consecutive ``rows``, a row lasting one log
    period."""
    edges = np.flatnonzero(np.diff(np.concatenate([[0], rows.astype(int), [0]])))
    return [(float(time_s[a]), float(time_s[b - 1] - time_s[a]) + LOG_DT_S)
            for a, b in zip(edges[::2], edges[1::2])]


def _mark_kinds(ax, logs, values: dict, loop: str) -> None:
    """Mark the rows of each run's ``values`` whose ``loop`` was served by a fallback."""
    for kind, _label, color, style in _KIND_MARKS:
        for index, log in logs.items():
            rows = _kind_rows(log, loop, kind)
            if rows.any():
                ax.plot(log["time_s"][rows], values[index][rows], ls="none", color=color,
                        alpha=0.6, zorder=3, **style)


def _kind_strip(ax, logs, loop: str, shares: dict | None) -> None:
    """One bar per run along time: where ``loop`` was served by the soft QP or the
    feedback; the legend gives each kind's share of all the loop's steps (``shares``)."""
    order = sorted(logs)
    for y, index in enumerate(order):
        log = logs[index]
        for kind, _label, color, _style in _KIND_MARKS:
            spans = _spans(log["time_s"], _kind_rows(log, loop, kind))
            if spans:
                ax.broken_barh(spans, (y - 0.4, 0.8), facecolors=color, edgecolors="none")
    handles = []
    for kind, label, color, _style in _KIND_MARKS:
        share = (shares or {}).get(loop, {}).get(kind)
        text = label + (f": {100 * share:.1f} % of all steps" if share is not None else "")
        handles.append(plt.Rectangle((0, 0), 1, 1, color=color, label=text))
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.005, 1.0), fontsize=7,
              title=loop, title_fontsize=7, frameon=False)
    ax.set_ylim(-0.6, len(order) - 0.4)
    ax.set_yticks(range(len(order)) if len(order) <= 10 else [])
    ax.set_yticklabels([str(i) for i in order] if len(order) <= 10 else [], fontsize=7)
    ax.set_ylabel(f"{loop[:3]}. loop\nrun", fontsize=8)
    ax.grid(True, axis="x", alpha=0.3)


def draw_estimate(ax, logs, deviation: dict, column: str, ref: str) -> None:
    """With estimated sensing (the log has ``COLUMN_est``): the estimate's deviation from
    the reference of the panel's worst run (largest true deviation), dashed, beside its
    true one."""
    estimated = [i for i, log in logs.items() if f"{column}_est" in log.columns]
    if not estimated:
        return
    worst = max(estimated, key=lambda i: float(np.nanmax(np.abs(deviation[i]))))
    log = logs[worst]
    ax.plot(log["time_s"], log[f"{column}_est"] - log[ref], color="black", lw=0.6, ls="--",
            label=f"run {worst:03d}: the EKF's estimate")
    ax.legend(loc="upper right", fontsize=7)


def _states(logs, settings, path: Path, shares: dict | None = None) -> None:
    marked = any(c in log.columns for log in logs.values() for c in _KIND_COLUMNS.values())
    strips = tuple(_KIND_COLUMNS) if marked else ()
    n = len(_STATE_PANELS)
    fig, axes = plt.subplots(n + len(strips), 1, figsize=(10, 8 + 1.6 * len(strips)),
                             sharex=True, height_ratios=[3] * n + [1.2] * len(strips))
    for ax, (column, ref, label, loop, bound) in zip(axes, _STATE_PANELS):
        deviation = {i: log[column] - log[ref] for i, log in logs.items()}
        for i, log in logs.items():
            ax.plot(log["time_s"], deviation[i], lw=0.5, alpha=0.7)
        _mark_kinds(ax, logs, deviation, loop)
        draw_estimate(ax, logs, deviation, column, ref)
        for sign in (-1, 1):
            ax.axhline(sign * bound, color="red", lw=2)
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
        # keep the bounds visible but let exceedances show
        values = np.concatenate(list(deviation.values()))
        span = max(1.5 * bound, float(np.nanpercentile(np.abs(values), 99.9)) * 1.1)
        ax.set_ylim(-span, span)
    for ax, loop in zip(axes[n:], strips):
        _kind_strip(ax, logs, loop, shares)
    axes[-1].set_xlabel("time [s]")
    title = (f"{settings.scenario}: state against the guidance's references, {len(logs)} runs; "
             "red: Table III bounds")
    if marked:
        title += "\nmarked and barred: loop served by the soft QP (magenta), the feedback (black)"
    if getattr(settings, "sensing", "ideal") == "estimated":
        title += "\nthe true state; dashed: the estimate of each panel's worst run"
    axes[0].set_title(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _battery_compute(out_dir: Path, settings, path: Path) -> None:
    summary = json.loads((out_dir / "summary.json").read_text())
    runs = [r for r in summary["runs"] if r.get("sim_time_s")]
    index = [r["index"] for r in runs]
    colors = ["tab:blue" if r["status"] == "completed" else "tab:red" for r in runs]
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    ax1.scatter(index, [r["battery_used_pct"] for r in runs], c=colors)
    ax1.set_ylabel("battery used [% of 37 Wh]")
    ax1.grid(True, alpha=0.3)
    ax1.set_title(f"{settings.scenario}: battery discharge and computational effort")
    effort = [r["wall_time_s"] / r["sim_time_s"] for r in runs]
    ax2.scatter(index, effort, c=colors, label="run wall time / simulated time")
    ax2.scatter(index, [r.get("compute_per_sim_s") or np.nan for r in runs], marker="x",
                color="black", label="autopilot time / simulated time")
    ax2.axhline(1.0, color="red", lw=1, ls="--", label="real time")
    ax2.set_yscale("log")
    ax2.set_ylabel("elapsed / simulated")
    ax2.set_xlabel("run")
    ax2.xaxis.set_major_locator(MaxNLocator(integer=True))
    ax2.grid(True, alpha=0.3, which="both")
    ax2.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _chip_load(logs, settings, path: Path) -> None:
    """The AVR's cycles per 0.1 s step over each run of a processor-in-the-loop campaign,
    against the chip's 3.2 M cycle budget (32 MHz x 0.1 s)."""
    from smpc_autopilot.embedded import CYCLE_BUDGET

    fig, ax = plt.subplots(figsize=(10, 4))
    worst = 0.0
    for index, log in sorted(logs.items()):
        cycles = log["avr_cycles"]
        worst = max(worst, float(np.nanmax(cycles, initial=0.0)))
        ax.plot(log["time_s"], cycles / 1e6, lw=0.6, label=f"run {index}")
    ax.axhline(CYCLE_BUDGET / 1e6, color="red", ls="--", lw=1.2, label="budget 3.2 M")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("AVR cycles per step [M]")
    ax.set_ylim(0.0, max(CYCLE_BUDGET, worst) * 1.1 / 1e6)
    ax.set_title(f"{settings.scenario}: the chip's load per step, both loops (worst "
                 f"{worst / 1e6:.2f} M = {100 * worst / CYCLE_BUDGET:.0f} % of the budget)")
    ax.grid(True, alpha=0.3)
    if len(logs) <= 10:
        ax.legend(fontsize=7, loc="upper right")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def guarantee_figure(result: dict, path: str | Path) -> Path:
    """Per-run shares of samples outside Table III's box, one panel per state, with epsilon
    (red dashed), the pooled share (blue) and its one-sided Clopper-Pearson upper bound
    (blue dotted); ``result`` is :func:`campaigns.experiments.violations.check_guarantee`'s."""
    states = list(result["states"])
    cols = 3
    rows = -(-len(states) // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(12, 2.6 * rows + 0.8), sharex=True,
                             squeeze=False)
    index = [r["index"] for r in result["per_run"]]
    eps, conf = result["epsilon"], result["confidence"]
    for ax, name in zip(axes.flat, states):
        e = result["states"][name]
        shares = np.array([100.0 * r["shares"][name] for r in result["per_run"]])
        ax.bar(index, shares, color="tab:orange", width=0.8, label="run share")
        ax.axhline(100.0 * eps, color="red", ls="--", lw=1.2, label=f"epsilon {eps:g}")
        ax.axhline(100.0 * e["violation_share"], color="tab:blue", lw=1.2, label="pooled")
        ax.axhline(100.0 * e["upper_bound"], color="tab:blue", ls=":", lw=1.5,
                   label=f"upper bound ({conf:g})")
        top = max(1.3 * 100.0 * eps, 1.1 * float(shares.max(initial=0.0)),
                  1.1 * 100.0 * e["upper_bound"])
        ax.set_ylim(0.0, top)
        ax.text(0.98, 0.95, f"runs outside {e['runs_with_violation']}/{e['runs']}, "
                f"run-unit bound {100.0 * e['run_upper_bound']:.1f} %",
                transform=ax.transAxes, ha="right", va="top", fontsize=7)
        ax.set_title(f"{name} (|d| > {e['bound']:g}): {e['verdict'].replace('_', ' ')}",
                     fontsize=9)
        ax.grid(True, alpha=0.3)
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    for ax in axes.flat[len(states):]:
        ax.set_visible(False)
    for ax in axes[:, 0]:
        ax.set_ylabel("samples outside [%]")
    for ax in axes[-1]:
        ax.set_xlabel("run")
    axes.flat[0].legend(fontsize=7, loc="upper left")
    fig.suptitle(f"{result.get('scenario') or result['campaign']}: share of 10 Hz samples "
                 f"outside Table III's box per run ({result['runs']} runs); the pooled bound "
                 "treats samples as independent", fontsize=10)
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def campaign_figures(out_dir: str | Path, settings: CampaignSettings) -> list[Path]:
    """Draw the campaign's figures into ``out_dir/figures``; returns their paths."""
    out_dir = Path(out_dir)
    folder = out_dir / "figures"
    folder.mkdir(exist_ok=True)
    logs = load_logs(out_dir, settings.runs)
    written = []
    if logs:
        summary = json.loads((out_dir / "summary.json").read_text())
        _tracks(logs, settings, folder / "tracks.png")
        _states(logs, settings, folder / "states.png",
                summary["aggregate"].get("loop_step_shares"))
        written += [folder / "tracks.png", folder / "states.png"]
        if all("avr_cycles" in log.columns for log in logs.values()):
            _chip_load(logs, settings, folder / "chip_load.png")
            written.append(folder / "chip_load.png")
    _battery_compute(out_dir, settings, folder / "battery_compute.png")
    written.append(folder / "battery_compute.png")
    guarantee = out_dir / "guarantee.json"
    if guarantee.is_file():
        written.append(guarantee_figure(json.loads(guarantee.read_text()),
                                        folder / "guarantee.png"))
    return written
