"""The 10 Hz flight log of one run: its columns (SI units in the names) and its CSV file.

A log is a float table, one row per 0.1 s, one header row in the file. Integer-valued
columns (waypoint index, QP status, counts) are stored as floats and written without a
fraction. Files are written atomically: to a temporary file in the same folder, then
``os.replace``, so a killed campaign never leaves half a run file behind.
"""

from __future__ import annotations

import io
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

__all__ = ["COLUMNS", "TIMING_COLUMNS", "FlightLog", "atomic_write_text", "read_log"]

#: Column names, in file order. ``d*`` columns are the state deviations the autopilot
#: regulates (state minus the reference state), the quantities bounded by Table III.
#: ``loop_long_kind`` and ``loop_lat_kind``: what served each loop's last step at or before
#: the row, 0 hard QP, 1 soft QP, 2 linear feedback, -1 no autopilot
#: (:mod:`campaigns.sil.loop_steps`; counts over all steps are in the run record, not here).
#: ``loop_long_kappa`` and ``loop_lat_kappa``: the reference governor's kappa of that step
#: (1: the reference trajectory was admissible as it was; < 1: it was moved toward the
#: measured state so that the hard QP stays feasible; :mod:`smpc_autopilot.autopilot`).
#: ``qp_solves`` and ``fallbacks`` count the autopilot steps (and the loop steps served by
#: a fallback) since the previous row.
COLUMNS: tuple[str, ...] = (
    "time_s",
    "north_m", "east_m", "h_m", "lat_deg", "lon_deg",
    "airspeed_mps", "v_north_mps", "v_east_mps", "v_down_mps",
    "u_mps", "alpha_rad", "theta_rad", "q_radps",
    "v_mps", "p_radps", "r_radps", "phi_rad", "psi_rad", "beta_rad",
    "u_ref_mps", "h_ref_m", "psi_ref_rad", "phi_ref_rad",
    "du_mps", "dalpha_rad", "dtheta_rad", "dq_radps", "dh_m",
    "dv_mps", "dp_radps", "dr_radps", "dphi_rad",
    "throttle_cmd", "elevator_cmd", "aileron_cmd",
    "throttle", "elevon_left", "elevon_right",
    "cte_m", "active_waypoint", "leg_index", "phase", "waypoints_reached", "mission_done",
    "battery_soc_pct", "battery_current_a", "battery_voltage_v",
    "qp_long_status", "qp_long_iterations", "qp_long_solve_s",
    "qp_lat_status", "qp_lat_iterations", "qp_lat_solve_s",
    "loop_long_kind", "loop_lat_kind", "loop_long_kappa", "loop_lat_kappa",
    "qp_solves", "fallbacks", "compute_s", "wall_s",
)

#: Columns holding wall-clock measurements: they differ between two runs of the same seed.
TIMING_COLUMNS: tuple[str, ...] = ("qp_long_solve_s", "qp_lat_solve_s", "compute_s", "wall_s")

_INTEGER_COLUMNS = frozenset({"active_waypoint", "leg_index", "phase", "waypoints_reached",
                              "mission_done",
                              "qp_long_status", "qp_long_iterations", "qp_lat_status",
                              "qp_lat_iterations", "loop_long_kind", "loop_lat_kind",
                              "qp_solves", "fallbacks"})


@dataclass(frozen=True)
class FlightLog:
    """A flight log: ``data[:, j]`` is column ``columns[j]``."""

    columns: tuple[str, ...]
    data: np.ndarray

    def __post_init__(self) -> None:
        if self.data.ndim != 2 or self.data.shape[1] != len(self.columns):
            raise ValueError(
                f"log data of shape {self.data.shape} does not match {len(self.columns)} columns"
            )

    def __getitem__(self, name: str) -> np.ndarray:
        return self.data[:, self.columns.index(name)]

    def __len__(self) -> int:
        return self.data.shape[0]

    def to_csv_text(self) -> str:
        """CSV text: one header row, then rows; reals with 10 significant digits."""
        formats = ["%d" if c in _INTEGER_COLUMNS else "%.10g" for c in self.columns]
        buffer = io.StringIO()
        buffer.write(",".join(self.columns) + "\n")
        if len(self):
            np.savetxt(buffer, self.data, fmt=formats, delimiter=",")
        return buffer.getvalue()

    def write_csv(self, path: str | Path) -> None:
        """Write the log to ``path`` atomically."""
        atomic_write_text(path, self.to_csv_text())


def atomic_write_text(path: str | Path, text: str) -> None:
    """Write ``text`` to ``path`` through a temporary file and ``os.replace``."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        with open(tmp, "w", encoding="utf-8") as handle:
            handle.write(text)
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()


def atomic_savefig(fig, path: str | Path, dpi: int) -> None:
    """Save a matplotlib figure to ``path`` through a temporary file and ``os.replace``
    (never half a PNG on disk), as :func:`atomic_write_text` does for text."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp{path.suffix}")
    try:
        fig.savefig(tmp, dpi=dpi)
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()


def read_log(path: str | Path) -> FlightLog:
    """Read a log written by :meth:`FlightLog.write_csv`."""
    path = Path(path)
    with open(path, encoding="utf-8") as handle:
        header = handle.readline().strip()
        columns = tuple(header.split(","))
        data = np.loadtxt(handle, delimiter=",", ndmin=2)
    if data.size == 0:
        data = np.empty((0, len(columns)))
    return FlightLog(columns, data)
