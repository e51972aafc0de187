"""Reference campaigns for the flight-regression check: what they are, how they are flown.

One short, deterministic campaign per mission of the paper, stored in ``tests/reference``:

* ``missions/<name>_short.plan``: the mission's first waypoints, every leg cut to at most
  :data:`MAX_LEG_M` along its own direction (the turn angles and the short connector legs
  are kept, so each reference flies several turns and waypoint switches in one to two
  minutes of simulated time);
* ``<name>/``: the output of ``python -m campaigns.run`` on it (``campaign.toml``,
  ``summary.json``, ``runs/run_NNN.json``), 2 runs, seed :data:`REFERENCE_SEED`, the
  mission's wind direction, with the run CSVs cut down to :data:`REFERENCE_COLUMNS` (the
  comparison reads the tracks from the CSVs and every metric from ``summary.json``).

``scripts/regenerate_references.py`` rebuilds them (flying each campaign twice and
refusing references that are not reproduced bit for bit); ``scripts/ci_flight_regression.py``
flies the same settings again and compares with ``python -m campaigns.compare``.
"""

from __future__ import annotations

import dataclasses
import math
import os
import shutil
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from campaigns.sil.flight_log import FlightLog, atomic_write_text, read_log
from campaigns.records import run_paths
from campaigns.scenarios import MISSIONS, WIND_TO_DEG
from campaigns.settings import CampaignSettings, load_campaign

__all__ = ["REPO_ROOT", "REFERENCE_DIR", "REFERENCE_COLUMNS", "REFERENCE_RUNS",
           "REFERENCE_SEED", "MAX_LEG_M", "ShortMission", "SHORT_MISSIONS",
           "write_short_mission", "fly_campaign", "store_reference", "reference_folders",
           "settings_for_checkout", "short_mission_argv", "write_config"]

REPO_ROOT = Path(__file__).resolve().parents[1]
REFERENCE_DIR = REPO_ROOT / "tests" / "reference"
#: Columns kept in the reference CSVs: the track, and what explains a difference in it.
REFERENCE_COLUMNS = ("time_s", "north_m", "east_m", "h_m", "cte_m", "waypoints_reached")
REFERENCE_RUNS = 2
REFERENCE_SEED = 7
#: Longest leg of a shortened mission, m.
MAX_LEG_M = 250.0


@dataclass(frozen=True)
class ShortMission:
    """A shortened mission: the first ``waypoints`` of mission ``name``, flown with
    ``sensing`` (``ideal``: the true state; ``estimated``: the EKF, the default)."""

    name: str
    waypoints: int
    sensing: str = "ideal"

    @property
    def file_name(self) -> str:
        return f"{self.name}_short.plan"

    @property
    def reference_name(self) -> str:
        """The reference's folder: the mission's name, with ``_estimated`` for the EKF's."""
        return self.name if self.sensing == "ideal" else f"{self.name}_{self.sensing}"


#: Landslide: one square of 250 m and the diagonal to the next (about 90 s); paddy: three
#: 220 m rows with their 20 m connectors (about 55 s); urban: four legs of the spiral. Each
#: flown on the true state (the paper's setting, kept bit for bit) and on the EKF's
#: estimate (the default sensing).
SHORT_MISSIONS = tuple(ShortMission(name, waypoints, sensing)
                       for sensing in ("ideal", "estimated")
                       for name, waypoints in (("landslide", 6), ("paddy", 10), ("urban", 5)))


def write_short_mission(short: ShortMission, folder: Path) -> Path:
    """Write ``folder/<name>_short.plan`` from ``campaigns/<name>.plan`` (see the module
    docstring); returns its path."""
    from guidance.mission_files import load_mission, mission_from_local, write_plan

    mission = load_mission(MISSIONS[short.name])
    wps = mission.waypoints[:short.waypoints]
    points = [(wps[0].north_m, wps[0].east_m, wps[0].altitude_m)]
    for a, b in zip(wps[:-1], wps[1:]):
        dn, de = b.north_m - a.north_m, b.east_m - a.east_m
        length = math.hypot(dn, de)
        scale = min(1.0, MAX_LEG_M / length)
        n0, e0, _ = points[-1]
        points.append((n0 + scale * dn, e0 + scale * de, b.altitude_m))
    short_mission = mission_from_local(
        (mission.home_lat_deg, mission.home_lon_deg, mission.home_altitude_m), points,
        source=short.file_name, cruise_speed_mps=mission.cruise_speed_mps)
    folder.mkdir(parents=True, exist_ok=True)
    return write_plan(short_mission, folder / short.file_name)


def fly_campaign(argv: list[str], out: Path, *, workers: int, log_path: Path | None = None
                 ) -> int:
    """Run ``python -m campaigns.run ARGV --out OUT --no-plots --workers N`` in a fresh
    process (from the repository root, where the SMPC design cache lives); returns its
    exit status. Its output goes to ``log_path`` (or is inherited)."""
    cmd = [sys.executable, "-m", "campaigns.run", *argv, "--out", str(out), "--no-plots",
           "--workers", str(workers)]
    env = dict(os.environ, PYTHONHASHSEED="0")
    if log_path is None:
        return subprocess.run(cmd, cwd=REPO_ROOT, env=env).returncode
    with open(log_path, "w", encoding="utf-8") as handle:
        return subprocess.run(cmd, cwd=REPO_ROOT, env=env, stdout=handle,
                              stderr=subprocess.STDOUT).returncode


def store_reference(campaign: Path, dest: Path) -> Path:
    """Copy a campaign folder into ``dest`` as a reference: settings, summary and run
    records as written, run CSVs cut to :data:`REFERENCE_COLUMNS`. Built next to ``dest``
    and swapped in at the end, so an interrupted store leaves the old reference."""
    settings = load_campaign(campaign / "campaign.toml")
    tmp = dest.with_name(f".{dest.name}.tmp")
    if tmp.exists():
        shutil.rmtree(tmp)
    (tmp / "runs").mkdir(parents=True)
    shutil.copy2(campaign / "campaign.toml", tmp / "campaign.toml")
    shutil.copy2(campaign / "summary.json", tmp / "summary.json")
    for index in range(settings.runs):
        csv_path, json_path = run_paths(campaign, index)
        log = read_log(csv_path)
        keep = [log.columns.index(c) for c in REFERENCE_COLUMNS]
        FlightLog(REFERENCE_COLUMNS, np.ascontiguousarray(log.data[:, keep])).write_csv(
            run_paths(tmp, index)[0])
        shutil.copy2(json_path, run_paths(tmp, index)[1])
    old = dest.with_name(f".{dest.name}.old")
    if dest.exists():
        if old.exists():
            shutil.rmtree(old)
        dest.rename(old)
    tmp.rename(dest)
    if old.exists():
        shutil.rmtree(old)
    return dest


def reference_folders(root: Path = REFERENCE_DIR) -> list[Path]:
    """The reference campaign folders under ``root`` (those with a ``campaign.toml``)."""
    return sorted(p for p in root.iterdir() if p.is_dir() and not p.name.startswith(".")
                  and (p / "campaign.toml").is_file()) if root.is_dir() else []


def settings_for_checkout(reference: Path) -> CampaignSettings:
    """A reference's settings with ``mission_path`` pointing at this checkout's copy of its
    mission (``tests/reference/missions/<file>``): the stored path is the one of the
    machine that made the reference."""
    settings = load_campaign(reference / "campaign.toml")
    local = reference.parent / "missions" / Path(settings.mission_path).name
    return dataclasses.replace(settings, mission_path=str(local))


def short_mission_argv(short: ShortMission, plan: Path) -> list[str]:
    """``campaigns.run`` arguments of a reference campaign on ``plan``."""
    return [str(plan), "--runs", str(REFERENCE_RUNS), "--seed", str(REFERENCE_SEED),
            "--wind-direction", repr(WIND_TO_DEG[short.name]), "--sensing", short.sensing]


def write_config(settings: CampaignSettings, path: Path) -> Path:
    """Write settings as a ``campaign.toml`` for ``campaigns.run --config``."""
    atomic_write_text(path, settings.to_toml())
    return path
