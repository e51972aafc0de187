"""Inputs of the trajectory comparison: campaign folders or single run CSVs, and their pairing.

A campaign folder is what ``python -m campaigns.run`` writes: ``campaign.toml`` (the
settings), ``summary.json`` (one record per run: index, seed, drawn parameters, status and
metrics) and ``runs/run_NNN.csv`` (the 10 Hz logs, read with
:func:`campaigns.sil.flight_log.read_log`). A single run CSV may stand alone; its record is the
``run_NNN.json`` next to it if there is one (else its metrics are computed from the log),
and its settings are the ``campaign.toml`` of the campaign folder it lies in, if any.

Two inputs can be compared when their runs pair one to one by index and seed, and when
they fly the same scenario: the same mission (same waypoints), the same Monte Carlo
settings (uncertainty, wind, turbulence, time cap). Anything else is a
:class:`CompareInputError`: one line, exit status 2.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

from campaigns.sil.flight_log import FlightLog, read_log
from campaigns.records import COMPLETED, run_paths
from campaigns.settings import CampaignSettings, SettingsError, load_campaign

__all__ = ["CompareInputError", "RunData", "CampaignData", "load_input", "pair_runs",
           "check_same_scenario", "planned_path_of", "TRACK_COLUMNS", "SCENARIO_FIELDS"]

#: Columns a log must have to be compared.
TRACK_COLUMNS = ("time_s", "north_m", "east_m", "h_m")

#: Settings that must agree for two campaigns to fly the same scenario (the mission is
#: compared by its waypoints, the seed through the runs' own seeds).
SCENARIO_FIELDS = ("uncertainty", "wind_max_mps", "wind_to_deg", "turbulence_w20_mps",
                   "max_sim_time_s")

#: Drawn parameters of a run that must agree between paired runs.
_SPEC_FIELDS = ("mass_scale", "speed_scale", "inertia_scale", "wind_mps", "wind_to_deg",
                "turbulence_seed")


class CompareInputError(ValueError):
    """Inputs that cannot be compared; the message is one line naming what is wrong."""


@dataclass(frozen=True)
class RunData:
    """One run to compare.

    Attributes
    ----------
    index : int
        Run number in its campaign.
    seed : int or None
        The run's own seed (None for a bare CSV without its record).
    status : str
        ``completed`` or ``failed`` (from the record; a bare CSV counts as completed).
    record : dict
        The run's record as in ``summary.json`` (metrics at its top level).
    log : FlightLog
        The 10 Hz log (possibly without rows, for a run that failed before flying).
    csv_path : Path
        Where the log was read from.
    """

    index: int
    seed: int | None
    status: str
    record: dict
    log: FlightLog
    csv_path: Path


@dataclass(frozen=True)
class CampaignData:
    """A comparison input.

    Attributes
    ----------
    label : str
        ``REF`` or ``NEW``, for messages.
    path : Path
        The folder or CSV given.
    kind : str
        ``campaign`` or ``run``.
    settings : CampaignSettings or None
        From ``campaign.toml`` (None for a bare CSV outside a campaign folder).
    runs : dict of int to RunData
        By run index.
    mission_path : Path or None
        The mission file, found (see :func:`_find_mission`), or None.
    """

    label: str
    path: Path
    kind: str
    settings: CampaignSettings | None
    runs: dict
    mission_path: Path | None

    def describe(self) -> str:
        """One line: what this input is."""
        if self.settings is None:
            return f"{self.path} (run CSV)"
        s = self.settings
        return (f"{self.path} ({s.scenario}, {s.controller} at {s.controller_dt_s:g} s, "
                f"seed {s.seed}, {len(self.runs)} run{'s' if len(self.runs) != 1 else ''})")


def _read_json(path: Path, label: str) -> dict:
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise CompareInputError(f"{label} {path}: missing") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise CompareInputError(f"{label} {path}: not readable JSON ({exc})") from None
    if not isinstance(data, dict):
        raise CompareInputError(f"{label} {path}: expected a JSON object")
    return data


def _read_track(path: Path, label: str) -> FlightLog:
    try:
        log = read_log(path)
    except FileNotFoundError:
        raise CompareInputError(f"{label} {path}: run log missing") from None
    except (OSError, ValueError, UnicodeDecodeError) as exc:
        first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise CompareInputError(f"{label} {path}: not a flight log ({first})") from None
    missing = [c for c in TRACK_COLUMNS if c not in log.columns]
    if missing:
        raise CompareInputError(f"{label} {path}: not a flight log (no column {missing[0]!r})")
    return log


def _load_settings(path: Path, label: str) -> CampaignSettings:
    try:
        return load_campaign(path)
    except SettingsError as exc:
        raise CompareInputError(f"{label} {exc}") from None


def _find_mission(settings: CampaignSettings, folder: Path) -> Path | None:
    """The mission file of a campaign: a file of ``mission_path``'s name in the campaign
    folder, in a ``missions/`` folder next to it, or next to it (references travel with
    their missions: another checkout's absolute path must not win), else ``mission_path``
    itself if it exists, else the named mission of that scenario."""
    from campaigns.scenarios import MISSIONS

    given = Path(settings.mission_path)
    for candidate in (folder / given.name, folder.parent / "missions" / given.name,
                      folder.parent / given.name):
        if candidate.is_file():
            return candidate
    if given.is_file():
        return given
    if settings.scenario in MISSIONS and MISSIONS[settings.scenario].is_file():
        return MISSIONS[settings.scenario]
    return None


def _run_from_record(record: dict, csv_path: Path, label: str) -> RunData:
    index = record.get("index")
    if not isinstance(index, int):
        raise CompareInputError(f"{label} {csv_path.parent.parent}: a run record has no index")
    status = record.get("status", "missing")
    if status not in (COMPLETED, "failed"):
        raise CompareInputError(
            f"{label} {csv_path.parent.parent}: run {index} has no record ({status}); "
            "the campaign is incomplete")
    seed = record.get("seed")
    return RunData(index, seed if isinstance(seed, int) else None, status, record,
                   _read_track(csv_path, label), csv_path)


def _load_campaign(folder: Path, label: str) -> CampaignData:
    toml = folder / "campaign.toml"
    if not toml.is_file():
        raise CompareInputError(f"{label} {folder}: no campaign.toml (not a campaign folder)")
    settings = _load_settings(toml, label)
    summary = _read_json(folder / "summary.json", label)
    records = summary.get("runs")
    if not isinstance(records, list) or not records:
        raise CompareInputError(f"{label} {folder / 'summary.json'}: no runs")
    runs = {}
    for record in records:
        if not isinstance(record, dict):
            raise CompareInputError(f"{label} {folder / 'summary.json'}: a run is not an object")
        index = record.get("index")
        if not isinstance(index, int) or index < 0:
            raise CompareInputError(f"{label} {folder / 'summary.json'}: a run has no index")
        if index in runs:
            raise CompareInputError(
                f"{label} {folder / 'summary.json'}: run {index} listed twice")
        runs[index] = _run_from_record(record, run_paths(folder, index)[0], label)
    return CampaignData(label, folder, "campaign", settings, runs,
                        _find_mission(settings, folder))


def _load_run_csv(path: Path, label: str) -> CampaignData:
    log = _read_track(path, label)
    sibling = path.with_suffix(".json")
    if sibling.is_file():
        record = _read_json(sibling, label)
    else:
        from campaigns.metrics import compute_metrics

        record = {"index": 0, "seed": None, "status": COMPLETED}
        if len(log):
            try:
                record.update(compute_metrics(log).to_dict())
            except (KeyError, ValueError) as exc:  # a log without the metric columns
                raise CompareInputError(f"{label} {path}: not a flight log ({exc})") from None
    index = record.get("index") if isinstance(record.get("index"), int) else 0
    seed = record.get("seed") if isinstance(record.get("seed"), int) else None
    status = record.get("status", COMPLETED)
    run = RunData(index, seed, status, record, log, path)
    settings, mission = None, None
    folder = path.parent.parent
    if path.parent.name == "runs" and (folder / "campaign.toml").is_file():
        settings = _load_settings(folder / "campaign.toml", label)
        mission = _find_mission(settings, folder)
    return CampaignData(label, path, "run", settings, {index: run}, mission)


def load_input(path: str | Path, label: str) -> CampaignData:
    """Read a campaign folder or a run CSV (see the module docstring).

    Raises
    ------
    CompareInputError
        The path is missing, or is neither a campaign folder nor a flight-log CSV, or a
        file in it is missing or malformed.
    """
    path = Path(path)
    if path.is_dir():
        return _load_campaign(path, label)
    if path.is_file():
        if path.suffix.lower() != ".csv":
            raise CompareInputError(
                f"{label} {path}: expected a campaign folder or a run .csv file")
        return _load_run_csv(path, label)
    raise CompareInputError(f"{label} {path}: no such folder or file")


def pair_runs(ref: CampaignData, new: CampaignData) -> list[tuple[RunData, RunData]]:
    """Pairs of runs with the same index and seed, in index order.

    Two single CSVs pair with each other (their seeds must agree when both are known).

    Raises
    ------
    CompareInputError
        Different kinds of input, different sets of run indices, or a seed or drawn
        parameter that differs within a pair.
    """
    if ref.kind != new.kind:
        raise CompareInputError(
            f"REF {ref.path} is a {ref.kind} and NEW {new.path} a {new.kind}: "
            "give two campaign folders or two run CSVs")
    if ref.kind == "run":
        (a,), (b,) = ref.runs.values(), new.runs.values()
        pairs = [(a, b)]
    else:
        only_ref = sorted(set(ref.runs) - set(new.runs))
        only_new = sorted(set(new.runs) - set(ref.runs))
        if only_ref or only_new:
            which, idx = ("REF", only_ref[0]) if only_ref else ("NEW", only_new[0])
            raise CompareInputError(
                f"cannot pair runs: run {idx} is only in {which} "
                f"(REF has {len(ref.runs)} runs, NEW {len(new.runs)})")
        pairs = [(ref.runs[i], new.runs[i]) for i in sorted(ref.runs)]
    for a, b in pairs:
        if a.seed is not None and b.seed is not None and a.seed != b.seed:
            raise CompareInputError(
                f"cannot pair run {a.index}: seed {a.seed} in REF, {b.seed} in NEW")
        for name in _SPEC_FIELDS:
            va, vb = a.record.get(name), b.record.get(name)
            if va is not None and vb is not None and va != vb:
                raise CompareInputError(
                    f"cannot pair run {a.index}: {name} {va!r} in REF, {vb!r} in NEW")
    return pairs


def _waypoints(path: Path) -> list[tuple[float, float, float]] | None:
    from guidance.mission_files import load_mission

    try:
        mission = load_mission(path)
    except (OSError, ValueError):
        return None
    return [(round(w.north_m, 2), round(w.east_m, 2), round(w.altitude_m, 2))
            for w in mission.waypoints]


def check_same_scenario(ref: CampaignData, new: CampaignData) -> list[str]:
    """Check that both inputs fly the same scenario; returns notes on what differs but is
    allowed (the controller and its period).

    Raises
    ------
    CompareInputError
        A different mission (waypoints, or name when a mission file cannot be found) or a
        different Monte Carlo setting.
    """
    notes: list[str] = []
    if ref.settings is None or new.settings is None:
        return notes
    a, b = ref.settings, new.settings
    for name in SCENARIO_FIELDS:
        va, vb = getattr(a, name), getattr(b, name)
        if not (va == vb or (isinstance(va, float) and math.isclose(va, vb, abs_tol=1e-12))):
            raise CompareInputError(
                f"mismatched scenario: {name} = {va!r} in REF, {vb!r} in NEW")
    wa = _waypoints(ref.mission_path) if ref.mission_path else None
    wb = _waypoints(new.mission_path) if new.mission_path else None
    if wa is not None and wb is not None:
        if wa != wb:
            detail = (f"{len(wa)} waypoints in REF, {len(wb)} in NEW" if len(wa) != len(wb)
                      else f"waypoint {next(i for i, (p, q) in enumerate(zip(wa, wb)) if p != q)}"
                      " differs")
            raise CompareInputError(
                f"mismatched scenario: mission {a.scenario} ({Path(a.mission_path).name}) "
                f"in REF, {b.scenario} ({Path(b.mission_path).name}) in NEW: {detail}")
    elif a.scenario != b.scenario or Path(a.mission_path).name != Path(b.mission_path).name:
        raise CompareInputError(
            f"mismatched scenario: mission {a.scenario} in REF, {b.scenario} in NEW")
    for name in ("controller", "controller_dt_s"):
        if getattr(a, name) != getattr(b, name):
            notes.append(f"{name} differs: {getattr(a, name)!r} in REF, "
                         f"{getattr(b, name)!r} in NEW")
    return notes


def planned_path_of(ref: CampaignData, new: CampaignData):
    """``(north, east, source)`` of the planned path both tracks are measured along: the
    mission's waypoints (REF's file, else NEW's), or None when neither input names a
    mission file that can be read."""
    from guidance.mission_files import load_mission

    for data in (ref, new):
        if data.mission_path is None:
            continue
        try:
            mission = load_mission(data.mission_path)
        except (OSError, ValueError):
            continue
        north = [w.north_m for w in mission.waypoints]
        east = [w.east_m for w in mission.waypoints]
        return north, east, str(data.mission_path)
    return None

