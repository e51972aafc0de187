"""A simulated vehicle that a ground station flies: wait for a mission, fly it, report, wait.

:class:`Vehicle` is what ``python -m campaigns.fly`` runs. Between flights it sends
heartbeats and accepts mission uploads; each accepted (or given) mission is flown by the
SIL loop with the SMPC (or LQMPC) autopilot, commandable from the ground station
(:mod:`campaigns.sil.flight_modes`, :mod:`campaigns.telemetry.commands`), paced against the
wall clock. A flight ends when its mission is done, when the ground station ends it (a
forced disarm), or at the time limit; a flight that fails (the plant departs, the
autopilot raises) is reported (``STATUSTEXT`` and stderr) and the vehicle waits for the
next mission: a failure never ends the vehicle process.
"""

from __future__ import annotations

import tempfile
import time
import dataclasses
from dataclasses import dataclass
from pathlib import Path

from campaigns.settings import DEFAULT_SENSING
from campaigns.sil.flight_modes import DEFAULT_LOITER_RADIUS_M
from campaigns.telemetry.link import VehicleLink
from campaigns.telemetry.mavlink import mavlink
from campaigns.telemetry.observer import TelemetryObserver
from campaigns.telemetry.parameters import ParameterTable

__all__ = ["FlightReport", "Vehicle", "VehicleOptions"]

#: Default time limit of a flight, s: about the battery's endurance at cruise (70 min).
DEFAULT_FLIGHT_LIMIT_S = 4500.0


@dataclass(frozen=True)
class VehicleOptions:
    """How the vehicle flies its missions.

    Attributes
    ----------
    controller : str
        ``smpc`` or ``lqmpc``.
    guidance : str
        The mission's lateral guidance law (:data:`guidance.laws.GUIDANCE_LAWS`); the
        circles of the other modes are the loiter guidance's whatever it is.
    speedup : float
        Simulated seconds per wall second (``math.inf``: as fast as it goes).
    seed : int
        Turbulence seed of every flight (the plant's seed is ``seed + 1``).
    wind_mps, wind_to_deg : float
        Steady wind, m/s, toward ``wind_to_deg`` (degrees clockwise from north).
    max_sim_time_s : float
        Time limit of a flight, s.
    home_item : bool
        Missions carry home as item 0 (ArduPilot's convention: MAVProxy, Mission Planner);
        False: MAVLink's default, without it (QGroundControl with a generic vehicle).
    autopilot : str
        Where the SMPC's step runs: ``python`` or ``pil`` (the chip in simavr).
    sensing : str
        What the autopilot reads: ``estimated`` (the EKF, the default) or ``ideal`` (the
        true state).
    tables : CampaignSettings, optional
        A campaign whose ``[plant]``, ``[guidance]``, ``[smpc]`` and ``[qp]`` tables and
        turbulence every flight takes (``campaigns.fly --config``); its mission, runs,
        draws, wind and time limit are not used. None: the default tables.
    """

    controller: str = "smpc"
    guidance: str = "paper"
    speedup: float = 1.0
    seed: int = 0
    wind_mps: float = 0.0
    wind_to_deg: float = 0.0
    max_sim_time_s: float = DEFAULT_FLIGHT_LIMIT_S
    home_item: bool = True
    tables: object = None
    autopilot: str = "python"
    sensing: str = DEFAULT_SENSING


@dataclass(frozen=True)
class FlightReport:
    """How a flight ended: ``ok`` (it ended normally), one line for the pilot, its log
    (None if nothing was flown), the telemetry samples sent and the wall time it took."""

    ok: bool
    text: str
    log: object
    samples: int
    wall_s: float


class Vehicle:
    """The vehicle process's state: the link, its parameters, the flights flown.

    Parameters
    ----------
    url : str
        pymavlink connection string.
    options : VehicleOptions
        How missions are flown.
    autopilot_for : callable, optional
        ``autopilot_for(settings, spec)`` returns the autopilot of the next flight, or None
        for the controller of ``options`` (a test puts a double in this way).
    """

    def __init__(self, url: str, options: VehicleOptions, autopilot_for=None) -> None:
        from aircraft.model import NOMINAL_AIRSPEED_MPS
        from campaigns.sil.loop import guidance_settings_for

        self.options = options
        tables = options.tables
        base = guidance_settings_for(NOMINAL_AIRSPEED_MPS,
                                     None if tables is None else tables.guidance_settings)
        parameters = ParameterTable.from_settings(base, DEFAULT_LOITER_RADIUS_M)
        self.link = VehicleLink(url, None, parameters, base_settings=base,
                                home_item=options.home_item)
        self.link.check_start = self._check_start
        self.flights = 0
        self._autopilot_for = autopilot_for

    def _settings(self, scenario: str, mission_path: str):
        from campaigns.settings import CampaignSettings

        o = self.options
        flight = dict(scenario=scenario, mission_path=mission_path,
                      controller=o.controller, guidance=o.guidance,
                      controller_dt_s=0.1 if o.controller == "smpc" else 0.01,
                      seed=o.seed, runs=1, uncertainty=0.0, wind_max_mps=abs(o.wind_mps),
                      wind_to_deg=o.wind_to_deg, max_sim_time_s=o.max_sim_time_s,
                      autopilot=o.autopilot, sensing=o.sensing)
        if o.tables is None:
            return CampaignSettings(**flight)
        return dataclasses.replace(o.tables, **flight)

    def _spec(self):
        from campaigns.montecarlo import RunSpec

        o = self.options
        return RunSpec(index=0, seed=o.seed, mass_scale=1.0, speed_scale=1.0,
                       inertia_scale=1.0, wind_mps=o.wind_mps, wind_to_deg=o.wind_to_deg,
                       turbulence_seed=o.seed + 1)

    def _check_start(self, mission) -> None:
        """Raise ValueError if the plant cannot start a flight of ``mission``."""
        from campaigns.sil.loop import plant_settings_for

        plant_settings_for(self._settings("uploaded", "<upload>"), self._spec(), mission)

    def wait_for_mission(self, timeout_s: float):
        """Heartbeats and answers until a mission is uploaded (returned), or None after
        ``timeout_s`` of wall time."""
        link = self.link
        link.uploaded = None
        link.accept_uploads = True
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            link.idle()
            if link.uploaded is not None:
                return link.uploaded
            time.sleep(0.01)
        return None

    def fly(self, mission, scenario: str = "uploaded", mission_path: str | None = None
            ) -> FlightReport:
        """Fly ``mission`` (from ``mission_path`` if it is a file; written to a temporary
        ``.plan`` otherwise) and report; never raises for a failed flight."""
        from campaigns.sil import loop as sil
        from guidance.mission_files import write_plan

        with tempfile.TemporaryDirectory(prefix="mh850-fly-") as tmp:
            if mission_path is None:
                mission_path = str(write_plan(mission, Path(tmp) / "uploaded.plan"))
            settings = self._settings(scenario, mission_path)
            observer = TelemetryObserver(self.link, mission, self.options.speedup)
            spec = self._spec()
            autopilot = (None if self._autopilot_for is None
                         else self._autopilot_for(settings, spec))
            self.flights += 1
            started = time.monotonic()
            try:
                flight = sil.fly(settings, spec, observer=observer,
                                 navigator=observer.attach, autopilot=autopilot)
            except KeyboardInterrupt:
                self.link.end_flight("flight interrupted", mavlink.MAV_SEVERITY_WARNING)
                raise
            except Exception as error:  # noqa: BLE001 - a failed flight must not end the vehicle
                partial = error.partial_log if isinstance(error, sil.FlightFailed) else None
                flown = partial["time_s"][-1] if partial is not None and len(partial) else 0.0
                text = " ".join(f"flight failed after {flown:.1f} s: {error}".split())
                self.link.end_flight(text[:200], mavlink.MAV_SEVERITY_ERROR)
                return FlightReport(False, text, partial, observer.samples,
                                    time.monotonic() - started)
        log = flight.log
        reached = int(log["waypoints_reached"][-1])
        navigator = observer.navigator
        why = ("ended by the ground station" if navigator is not None and navigator.stop_requested
               else "mission complete" if bool(log["mission_done"][-1])
               else f"time limit {settings.max_sim_time_s:g} s")
        text = (f"flight ended ({why}): {log['time_s'][-1]:.1f} s, waypoints reached "
                f"{reached}/{len(mission.waypoints)}, battery {log['battery_soc_pct'][-1]:.1f} %")
        self.link.end_flight(text)
        return FlightReport(True, text, log, observer.samples, time.monotonic() - started)

    def close(self) -> None:
        """Close the link."""
        self.link.close()
