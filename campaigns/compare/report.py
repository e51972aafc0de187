"""The report of ``python -m campaigns.compare --report DIR``: markdown and overlay figures.

* ``DIR/report.md``: the two inputs, the tolerances, the verdict, one table per run pair
  (every metric, FAIL marked), the log rows where a failing pair differs most, and the
  figure of the pair;
* ``DIR/run_NNN.png``: REF and NEW over the planned path seen from above, altitude against
  progress along the planned path, and the horizontal deviation against time under both
  alignments with the tolerances drawn.

Figures are drawn with matplotlib's Agg backend (no display). Every file is written
through a temporary file and ``os.replace``.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from campaigns.compare.comparison import (Comparison, PairComparison, differing_rows,  # noqa: E402
                                          table_rows, verdict)
from campaigns.compare.align import PATH_WINDOW_M  # noqa: E402
from campaigns.compare.align import Track, deviation_profile  # noqa: E402
from campaigns.sil.flight_log import atomic_savefig, atomic_write_text  # noqa: E402
from campaigns.tables import markdown_header, markdown_row  # noqa: E402

__all__ = ["write_report", "pair_figure", "report_markdown"]


def _profiles(pair: PairComparison):
    """Per-sample horizontal deviation of REF's samples: by path and by time."""
    r, n = pair.ref.log, pair.new.log
    by_path, _ = deviation_profile(Track.from_log(r, pair.ref_progress_m),
                                   Track.from_log(n, pair.new_progress_m), PATH_WINDOW_M)
    t = r["time_s"]
    if len(n):
        inside = (t >= n["time_s"][0]) & (t <= n["time_s"][-1])
        by_time = np.full(t.size, np.nan)
        by_time[inside] = np.hypot(
            np.interp(t[inside], n["time_s"], n["north_m"]) - r["north_m"][inside],
            np.interp(t[inside], n["time_s"], n["east_m"]) - r["east_m"][inside])
    else:
        by_time = np.full(t.size, np.nan)
    return t, by_path, by_time


def pair_figure(comparison: Comparison, pair: PairComparison, path: Path) -> Path:
    """Overlay figure of one pair (see the module docstring), written to ``path``."""
    north, east = comparison.planned_path
    r, n = pair.ref.log, pair.new.log
    tol = comparison.tolerances
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.8))
    ax = axes[0]
    ax.plot(east, north, "k--", lw=0.8, label="planned path")
    ax.plot(r["east_m"], r["north_m"], color="tab:blue", lw=1.6, label="REF")
    ax.plot(n["east_m"], n["north_m"], color="tab:red", lw=1.0, label="NEW")
    ax.set_xlabel("east (m)")
    ax.set_ylabel("north (m)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_title("track")
    ax.legend(loc="best", fontsize=8)
    ax = axes[1]
    ax.plot(pair.ref_progress_m, r["h_m"], color="tab:blue", lw=1.6, label="REF")
    ax.plot(pair.new_progress_m, n["h_m"], color="tab:red", lw=1.0, label="NEW")
    ax.set_xlabel("progress along planned path (m)")
    ax.set_ylabel("altitude h (m)")
    ax.set_title("altitude")
    ax.legend(loc="best", fontsize=8)
    ax = axes[2]
    t, by_path, by_time = _profiles(pair)
    ax.plot(t, by_time, color="tab:gray", lw=1.0, label="aligned by time")
    ax.plot(t, by_path, color="tab:purple", lw=1.4, label="aligned by path")
    ax.axhline(tol.horizontal_path_max_m, color="tab:purple", ls=":", lw=1,
               label=f"path tolerance {tol.horizontal_path_max_m:g} m")
    if np.isfinite(tol.horizontal_time_max_m):
        ax.axhline(tol.horizontal_time_max_m, color="tab:gray", ls=":", lw=1,
                   label=f"time tolerance {tol.horizontal_time_max_m:g} m")
    ax.set_xlabel("REF time (s)")
    ax.set_ylabel("horizontal deviation (m)")
    ax.set_title("deviation of REF's samples from NEW")
    ax.legend(loc="best", fontsize=8)
    names = [m.name for m in pair.failures]
    status = "within tolerance" if pair.passed else "OUT OF TOLERANCE: " + ", ".join(
        names[:4]) + (f" and {len(names) - 4} more" if len(names) > 4 else "")
    fig.suptitle(f"run {pair.index} (seed {pair.seed}): {status}", fontsize=11,
                 color="black" if pair.passed else "tab:red")
    fig.tight_layout()
    try:
        atomic_savefig(fig, path, dpi=90)
    finally:
        plt.close(fig)
    return path


def report_markdown(comparison: Comparison, figures: dict[int, str]) -> str:
    """The markdown text of the report; ``figures`` maps run index to figure file name."""
    lines = ["# Trajectory comparison", "",
             f"- REF: `{comparison.ref.describe()}`",
             f"- NEW: `{comparison.new.describe()}`",
             f"- planned path: `{comparison.path_source}`"]
    lines += [f"- note: {note}" for note in comparison.notes]
    lines += ["", f"**{verdict(comparison)}**", "", "## Tolerances", "",
              *markdown_header(("metric", "tolerance"))]
    for f in dataclasses.fields(comparison.tolerances):
        lines.append(markdown_row([f.name, f"{getattr(comparison.tolerances, f.name):g}"]))
    rows = table_rows(comparison)
    header = rows[0][2:]
    for pair in comparison.pairs:
        lines += ["", f"## Run {pair.index} (seed {pair.seed}): "
                  + ("within tolerance" if pair.passed else "**out of tolerance**"), "",
                  *markdown_header(header)]
        for row in rows[1:]:
            if row[0] == str(pair.index):
                cells = row[2:]
                if cells[5] == "FAIL":
                    cells = [f"**{c}**" if c else c for c in cells]
                lines.append(markdown_row(cells))
        if not pair.passed and differing_rows(pair):
            lines += ["", "```", *differing_rows(pair), "```"]
        if pair.index in figures:
            lines += ["", f"![run {pair.index}]({figures[pair.index]})"]
    return "\n".join(lines) + "\n"


def write_report(comparison: Comparison, out_dir: str | Path) -> list[Path]:
    """Write the figures and ``report.md`` into ``out_dir``; returns the paths written."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    written, figures = [], {}
    for pair in comparison.pairs:
        name = f"run_{pair.index:03d}.png"
        written.append(pair_figure(comparison, pair, out_dir / name))
        figures[pair.index] = name
    report = out_dir / "report.md"
    atomic_write_text(report, report_markdown(comparison, figures))
    written.append(report)
    return written
