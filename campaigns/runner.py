"""Run a campaign: plan (draw every run), run (process pool or Dask), store (one file per run).

The main process owns the output folder: workers fly and return a :class:`RunOutcome`
(record and log, plain picklable data); the main process writes ``runs/run_NNN.csv`` and
then ``runs/run_NNN.json``, each atomically, as results arrive. A run counts as complete
when its JSON says so and its CSV exists, so a killed campaign resumes where it stopped.
"""

from __future__ import annotations

import os
import time
import traceback
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from aircraft.model import NOMINAL_AIRSPEED_MPS
from campaigns.sil.flight_log import COLUMNS, FlightLog
from campaigns.metrics import compute_metrics
from campaigns.montecarlo import RunSpec, draw_runs
from campaigns.progress import Progress
from campaigns.records import COMPLETED, FAILED, RunRecord, completed_indices, run_paths
from campaigns.records import write_summary
from campaigns.settings import CampaignSettings
from campaigns.stopping import end_children, start_worker, stop_on_signals

__all__ = ["TelemetryRequest", "RunOutcome", "execute_run", "longest_first", "run_campaign",
           "CampaignResult", "KILL_AFTER_RUNS_ENV", "KILLED_EXIT"]

#: The kill test's fault hook: with this environment variable set to ``k`` (an integer >= 1),
#: a campaign's process ends at once after storing its ``k``-th run of the call, as a kill
#: would end it (``os._exit``: no summary, nothing cleaned up), so that resuming can be
#: tested at a defined point instead of racing a kill against the runs.
KILL_AFTER_RUNS_ENV = "MH850_CAMPAIGN_KILL_AFTER_RUNS"
#: The exit status of a process the hook ended (128 + SIGKILL, as a shell reports a kill).
KILLED_EXIT = 137


@dataclass(frozen=True)
class TelemetryRequest:
    """Stream every run over MAVLink (``campaigns.telemetry``) to ``url``, run ``i`` as
    system ``i + 1``, paced ``speedup`` times faster than real time. Each run's link is
    opened inside the worker that flies it (on port + ``i`` for an address it listens on,
    :func:`campaigns.telemetry.url_for_run`). A ground station sees the runs and their
    missions, parameters and modes, but cannot change them: the flights are the
    campaign's, bit for bit the same as without telemetry."""

    url: str
    speedup: float = 1.0


#: What a ground station is told when it tries to change a campaign's run.
CAMPAIGN_READ_ONLY = "campaign run: the flight is fixed by the campaign settings"


def _telemetry_observer(settings: CampaignSettings, spec: RunSpec, request: TelemetryRequest):
    """(observer, link) for the SIL loop's 10 Hz hook and navigator hook, serving run
    ``spec.index`` as system ``spec.index + 1``."""
    from campaigns.sil import loop as sil
    from campaigns.sil.flight_modes import DEFAULT_LOITER_RADIUS_M
    from campaigns.telemetry import ParameterTable, VehicleLink, url_for_run
    from campaigns.telemetry.observer import TelemetryObserver

    mission = sil.mission_for(settings.mission_path)
    g = sil.guidance_settings_for(NOMINAL_AIRSPEED_MPS * spec.speed_scale,
                                  settings.guidance_settings)
    parameters = ParameterTable.from_settings(g, DEFAULT_LOITER_RADIUS_M)
    link = VehicleLink(url_for_run(request.url, spec.index), mission, parameters,
                       system_id=spec.index + 1, base_settings=g)
    link.read_only_reason = CAMPAIGN_READ_ONLY
    link.accept_uploads = False
    return TelemetryObserver(link, mission, request.speedup, commandable=False,
                             battery_energy_j=settings.plant.battery.total_energy_j), link


@dataclass(frozen=True)
class RunOutcome:
    """What a worker sends back: the run's record and its log (None if nothing was flown)."""

    record: RunRecord
    log: FlightLog | None


def execute_run(settings: CampaignSettings, spec: RunSpec,
                telemetry: TelemetryRequest | None = None, design=None,
                autopilot_for=None) -> RunOutcome:
    """Fly one run in this process; any exception becomes a failed record with its reason.
    With ``telemetry``, the run is streamed over MAVLink while it flies. ``design`` is the
    campaign's offline design, shipped by the main process (None: this process loads it).
    ``autopilot_for(settings, spec)``, if given, returns the autopilot that flies the run
    instead of the campaign's own (None: the campaign's): how tests put a double in."""
    from campaigns.sil import loop as sil

    if design is not None:
        sil.install_design(settings, design)
    start = time.perf_counter()
    link = None
    try:
        observer = navigator = None
        if telemetry is not None:
            observer, link = _telemetry_observer(settings, spec, telemetry)
            navigator = observer.attach  # hands the guidance back unchanged: read only
        autopilot = None if autopilot_for is None else autopilot_for(settings, spec)
        flight = sil.fly(settings, spec, observer=observer, navigator=navigator,
                         autopilot=autopilot)
    except sil.FlightFailed as failed:  # the loop's error, with what was flown before it
        return _failed_outcome(settings, spec, failed.__cause__ or failed, start,
                               failed.partial_log, failed.loop_steps)
    except Exception as exc:  # noqa: BLE001 - a run's failure must not stop the campaign
        return _failed_outcome(settings, spec, exc, start)  # before the loop: nothing flown
    finally:
        if link is not None:
            link.end_flight("run finished", accept_uploads=False)
            link.close()
    wall = time.perf_counter() - start
    metrics = compute_metrics(flight.log, *_heading_yardsticks(settings, spec))
    status, reason = COMPLETED, ""
    if settings.max_sim_time_s == 0 and not metrics.mission_completed:
        status = FAILED
        reason = (f"mission not finished after {metrics.sim_time_s:.0f} s simulated "
                  f"({metrics.waypoints_reached} waypoints reached)")
    return RunOutcome(RunRecord(spec, status, reason, wall, metrics, flight.extra), flight.log)


def _failed_outcome(settings: CampaignSettings, spec: RunSpec, error: BaseException,
                    start: float, partial: FlightLog | None = None,
                    loop_steps: dict | None = None) -> RunOutcome:
    """The failed record of a run that ``error`` ended: its reason names the error's type,
    message and where it was raised; its metrics are those of the ``partial`` log flown
    before it, its ``loop_steps`` the steps flown (both None when the flight did not start
    its loop)."""
    wall = time.perf_counter() - start
    metrics = (compute_metrics(partial, *_heading_yardsticks(settings, spec))
               if partial is not None and len(partial) else None)
    frames = traceback.extract_tb(error.__traceback__)
    where = f" ({Path(frames[-1].filename).name}:{frames[-1].lineno})" if frames else ""
    reason = f"{type(error).__name__}: {error}{where}"
    extra = {"loop_steps": loop_steps}
    return RunOutcome(RunRecord(spec, FAILED, reason, wall, metrics, extra), partial)


def _heading_yardsticks(settings: CampaignSettings, spec: RunSpec) -> tuple[float, float]:
    """The mission's planned turning for this run's turn radius, rad
    (:func:`campaigns.metrics.planned_turn_rad`), and the heading wander per second of an
    aircraft that holds its track in this run's gusts at the mission's median altitude,
    rad/s (:func:`aircraft.wind.track_hold_heading_wander_radps`; 0 in calm air)."""
    from aircraft.wind import track_hold_heading_wander_radps
    from campaigns.metrics import planned_turn_rad
    from campaigns.sil import loop as sil

    wps = sil.mission_for(settings.mission_path).waypoints
    airspeed = NOMINAL_AIRSPEED_MPS * spec.speed_scale
    radius = sil.guidance_settings_for(airspeed, settings.guidance_settings).turn_radius_m
    planned = planned_turn_rad([w.north_m for w in wps], [w.east_m for w in wps], radius)
    try:
        wander = track_hold_heading_wander_radps(
            airspeed, float(np.median([w.altitude_m for w in wps])), settings.turbulence_w20_mps)
    except ValueError:  # above the Dryden low-altitude model's 1000 ft
        wander = float("nan")
    return planned, wander


@dataclass(frozen=True)
class CampaignResult:
    """What a campaign did: the summary (as written) and the runs flown in this call."""

    summary: dict
    flown: int
    skipped: int

    @property
    def all_completed(self) -> bool:
        return self.summary["aggregate"]["completed"] == self.summary["aggregate"]["runs"]


def _store(out_dir: Path, outcome: RunOutcome) -> dict:
    csv_path, json_path = run_paths(out_dir, outcome.record.spec.index)
    log = outcome.log if outcome.log is not None else FlightLog(COLUMNS, np.empty((0, len(
        COLUMNS))))
    log.write_csv(csv_path)  # the log first: a record without its log is never "complete"
    outcome.record.write(json_path)
    return outcome.record.to_dict()


def _kill_after_runs() -> int:
    """The fault hook's ``k`` (:data:`KILL_AFTER_RUNS_ENV`); 0 when it is not set."""
    value = os.environ.get(KILL_AFTER_RUNS_ENV, "")
    return int(value) if value.strip() else 0


class _Storer:
    """Stores each run's outcome as it arrives (:func:`_store`), reports it to the progress
    line and, with the fault hook set (:data:`KILL_AFTER_RUNS_ENV`), ends the process after
    the hook's run."""

    def __init__(self, out_dir: Path, progress: Progress):
        self.out_dir, self.progress = out_dir, progress
        self.kill_after, self.stored = _kill_after_runs(), 0

    def __call__(self, outcome: RunOutcome) -> None:
        self.progress.update(_store(self.out_dir, outcome))
        self.stored += 1
        if self.stored == self.kill_after:
            os._exit(KILLED_EXIT)  # the fault hook: end as a kill would


def default_workers() -> int:
    """All cores this process may use."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        return os.cpu_count() or 1


def longest_first(specs) -> list:
    """The runs in the order a pool should start them: the slowest aircraft first.

    Greedy list scheduling in order of decreasing cost (Graham's LPT rule, Graham 1969)
    ends a pool's last run soon after the others; in index order the slowest run drawn last
    leaves one worker flying it alone. A run's wall time grows as its speed factor falls
    (a longer mission at a lower airspeed, and more of it on the QP: on seed 2468 the
    correlation of wall time with ``1 / speed_scale`` is 0.94 / 0.83 / 0.94 for landslide,
    paddy and urban), so ``speed_scale`` ascending stands in for decreasing cost; ties keep
    index order. Replaying those three campaigns' measured run times on two workers, index
    order makes the pool 1.89-1.92 x as fast as one worker, this order 1.96-1.99 x."""
    return sorted(specs, key=lambda spec: (spec.speed_scale, spec.index))


def _fly_on_dask(client, settings, todo, telemetry, design, autopilot_for, store) -> None:
    """The runs on a Dask cluster; a stop cancels the futures not yet stored."""
    from distributed import as_completed as dask_as_completed

    shipped = None if design is None else client.scatter(design, broadcast=True, hash=False)
    todo = longest_first(todo)
    futures = client.map(execute_run, [settings] * len(todo), todo, [telemetry] * len(todo),
                         [shipped] * len(todo), [autopilot_for] * len(todo), pure=False)
    try:
        for future in dask_as_completed(futures):
            store(future.result())
    except BaseException:
        client.cancel(futures)
        raise


def _fly_in_pool(n: int, settings, todo, telemetry, design, autopilot_for, store) -> None:
    """The runs on a pool of ``n`` processes, the slowest first. Each worker starts with the
    main process's design and watches it (:func:`campaigns.stopping.start_worker`); a stop
    (a signal, an error) cancels the runs not started and ends the workers."""
    from campaigns.sil import loop as sil

    pool = ProcessPoolExecutor(max_workers=n, initializer=start_worker,
                               initargs=(os.getpid(), sil.install_design, (settings, design)))
    try:
        futures = {pool.submit(execute_run, settings, spec, telemetry,
                               autopilot_for=autopilot_for): spec
                   for spec in longest_first(todo)}
        for future in as_completed(futures):
            spec = futures[future]
            try:
                outcome = future.result()
            except Exception as exc:  # noqa: BLE001 - the worker process died
                outcome = RunOutcome(RunRecord(spec, FAILED, f"worker died: {exc!r}",
                                               extra={"loop_steps": None}), None)
            store(outcome)
    except BaseException:
        pool.shutdown(wait=False, cancel_futures=True)
        end_children()
        raise
    pool.shutdown(wait=True)


def run_campaign(settings: CampaignSettings, out_dir: str | Path, *, workers: int = 0,
                 dask_client=None, telemetry: TelemetryRequest | None = None,
                 progress_stream=None, autopilot_for=None) -> CampaignResult:
    """Fly every run not yet complete in ``out_dir`` and write the summary.

    Parameters
    ----------
    settings : CampaignSettings
        The campaign (already written to ``out_dir/campaign.toml`` by the caller).
    out_dir : path
        Campaign folder; ``runs/`` is created in it.
    workers : int
        Processes of the pool (0: all cores; 1: in this process, no pool).
    dask_client : distributed.Client, optional
        Run on this Dask cluster instead of a local pool.
    telemetry : TelemetryRequest, optional
        Stream every run over MAVLink, each as its own system (paced: the runs' wall
        times then follow the pacing).
    autopilot_for : callable, optional
        ``autopilot_for(settings, spec)`` returns the autopilot of a run or None for the
        campaign's own (:func:`execute_run`); it must pickle to reach pool or Dask
        workers. Tests use it to fly a double that makes one run's plant depart.

    Raises
    ------
    campaigns.stopping.CampaignStopped
        On SIGTERM or SIGINT (a ``KeyboardInterrupt``): the workers are ended first, the
        runs already stored stay, no summary is written; a rerun resumes.
    """
    out_dir = Path(out_dir)
    (out_dir / "runs").mkdir(parents=True, exist_ok=True)
    for stale in (out_dir / "runs").glob(".run_*.tmp"):  # left by a killed campaign
        stale.unlink()
    specs = draw_runs(settings)
    done = completed_indices(out_dir, settings.runs)
    todo = [spec for spec in specs if spec.index not in done]
    design = None
    if todo:
        from campaigns.sil import loop as sil

        design = sil.prepare(settings)  # computed once here, shipped to every worker
    progress = Progress(settings.runs, skipped=len(done), stream=progress_stream)
    store = _Storer(out_dir, progress)
    try:
        with stop_on_signals():
            if dask_client is not None:
                _fly_on_dask(dask_client, settings, todo, telemetry, design, autopilot_for,
                             store)
            elif (workers or default_workers()) == 1 or len(todo) <= 1:
                for spec in todo:
                    store(execute_run(settings, spec, telemetry, autopilot_for=autopilot_for))
            else:
                _fly_in_pool(min(workers or default_workers(), len(todo)), settings, todo,
                             telemetry, design, autopilot_for, store)
    finally:
        progress.close()
    summary = write_summary(out_dir, settings)
    return CampaignResult(summary, flown=len(todo), skipped=len(done))
