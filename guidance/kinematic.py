"""A kinematic aircraft, and a mission flown by it with the guidance and the heading loop.

The aircraft flies at constant airspeed ``V`` and altitude (it holds ``h_ref``), its bank
follows ``phi_ref`` with a first-order lag ``tau``, and it turns at the coordinated rate:

    dphi/dt = (phi_ref - phi) / tau,   dpsi/dt = g tan(phi) / V,
    dN/dt = V cos(psi) + w_N,          dE/dt = V sin(psi) + w_E,

with an optional constant wind ``w``. It is integrated at the plant step (0.01 s; the
bank lag exactly, the heading by the rectangle rule, the position with the mid-step
heading), and the guidance and the heading loop run every 0.1 s, as in the SIL loop. This
is what the tests fly the missions with, and what ``scripts/plot_mission.py`` draws.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from aircraft.earth import GRAVITY_MPS2
from aircraft.model import NOMINAL_AIRSPEED_MPS
from guidance.laws import make_guidance
from guidance.references import NavState, Phase, ReachEvent
from guidance.settings import GuidanceSettings

__all__ = ["CteStatistics", "KinematicAircraft", "KinematicFlight", "StartPose", "crosswind",
           "fly_mission"]


class KinematicAircraft:
    """Constant-speed aircraft with a first-order roll response.

    Parameters
    ----------
    north_m, east_m, altitude_m, heading_rad : float
        Initial state (wings level).
    airspeed_mps : float
        Constant airspeed, m/s.
    roll_time_constant_s : float
        Time constant of the bank response to ``phi_ref``, s.
    wind_mps : (float, float)
        Constant wind ``(north, east)`` (where the air moves toward), m/s.
    step_s : float
        Integration step, s.
    """

    __slots__ = ("north_m", "east_m", "altitude_m", "heading_rad", "bank_rad", "airspeed_mps",
                 "wind_north_mps", "wind_east_mps", "step_s", "_decay", "_turn_gain")

    def __init__(self, north_m: float = 0.0, east_m: float = 0.0, altitude_m: float = 100.0,
                 heading_rad: float = 0.0, *, airspeed_mps: float = NOMINAL_AIRSPEED_MPS,
                 roll_time_constant_s: float = 0.3,
                 wind_mps: tuple[float, float] = (0.0, 0.0), step_s: float = 0.01) -> None:
        self.north_m, self.east_m, self.altitude_m = north_m, east_m, altitude_m
        self.heading_rad, self.bank_rad = heading_rad, 0.0
        self.airspeed_mps = airspeed_mps
        self.wind_north_mps, self.wind_east_mps = wind_mps
        self.step_s = step_s
        self._decay = 1.0 - math.exp(-step_s / roll_time_constant_s)
        self._turn_gain = GRAVITY_MPS2 / airspeed_mps

    def advance(self, phi_ref_rad: float, altitude_ref_m: float, duration_s: float) -> None:
        """Fly ``duration_s`` (a whole number of steps) with a constant bank reference."""
        v, dt = self.airspeed_mps, self.step_s
        psi, phi = self.heading_rad, self.bank_rad
        north, east = self.north_m, self.east_m
        for _ in range(round(duration_s / dt)):
            phi += self._decay * (phi_ref_rad - phi)
            turn = self._turn_gain * math.tan(phi) * dt
            mid = psi + 0.5 * turn
            north += (v * math.cos(mid) + self.wind_north_mps) * dt
            east += (v * math.sin(mid) + self.wind_east_mps) * dt
            psi += turn
        self.heading_rad = math.remainder(psi, 2.0 * math.pi)
        self.bank_rad, self.north_m, self.east_m = phi, north, east
        self.altitude_m = altitude_ref_m

    def nav_state(self) -> NavState:
        """The navigation state the guidance reads."""
        v, psi = self.airspeed_mps, self.heading_rad
        return NavState(self.north_m, self.east_m, self.altitude_m,
                        v * math.cos(psi) + self.wind_north_mps,
                        v * math.sin(psi) + self.wind_east_mps, psi, v)


@dataclass(frozen=True)
class CteStatistics:
    """Cross-track error on the straight phase.

    A straight run is a stretch of consecutive straight-phase samples on one leg. It
    settles at the first sample from which ``|CTE|`` stays inside the no-correction zone
    to the end of the run.

    Attributes
    ----------
    rms_m, max_m : float
        RMS and maximum of ``|CTE|`` over every straight-phase sample, m.
    settled_rms_m : float
        RMS of ``|CTE|`` over the settled samples, m (their maximum is inside the zone by
        definition).
    settled_fraction : float
        Share of straight-phase samples that are settled.
    max_settling_s : float
        Longest time from the start of a run to its settling, over the runs that settle, s.
    unsettled_runs : tuple of (int, float)
        ``(leg, duration_s)`` of each run that ends outside the zone.
    """

    rms_m: float
    max_m: float
    settled_rms_m: float
    settled_fraction: float
    max_settling_s: float
    unsettled_runs: tuple[tuple[int, float], ...]


@dataclass(frozen=True)
class KinematicFlight:
    """A mission flown by the kinematic aircraft; arrays sampled every guidance period.

    Attributes
    ----------
    time_s, north_m, east_m, heading_rad, bank_rad, psi_ref_rad, phi_ref_rad,
    cross_track_m : numpy.ndarray
        Aircraft state (before each update) and the references given.
    phase, leg, target : numpy.ndarray of int
        Guidance phase code, active leg and target waypoint.
    reach_events : tuple of ReachEvent
        Waypoints reached, in order.
    done : bool
        The mission ended (last waypoint reached) within the time limit.
    max_acceptable_cte_m : float
        The no-correction zone the flight was flown with, m.
    update_s : float
        Mean wall time of one guidance update, s.
    lead_delays_s : dict of int to float
        The lead turns' delays the guidance learnt, s, by turn angle (deg).
    """

    time_s: np.ndarray
    north_m: np.ndarray
    east_m: np.ndarray
    heading_rad: np.ndarray
    bank_rad: np.ndarray
    psi_ref_rad: np.ndarray
    phi_ref_rad: np.ndarray
    cross_track_m: np.ndarray
    phase: np.ndarray
    leg: np.ndarray
    target: np.ndarray
    reach_events: tuple[ReachEvent, ...]
    done: bool
    max_acceptable_cte_m: float
    update_s: float
    lead_delays_s: dict[int, float] = dataclasses.field(default_factory=dict)

    @property
    def duration_s(self) -> float:
        """Time from the start to the last sample, s."""
        return float(self.time_s[-1])

    def straight_runs(self) -> list[np.ndarray]:
        """Sample indices of each straight run (consecutive straight samples, one leg)."""
        straight = self.phase == Phase.STRAIGHT
        breaks = np.flatnonzero((np.diff(self.leg) != 0) | (np.diff(straight) != 0)) + 1
        return [run for run in np.split(np.arange(self.leg.size), breaks) if straight[run[0]]]

    def cte_statistics(self) -> CteStatistics:
        """CTE on the straight phase (see :class:`CteStatistics`)."""
        cte = np.abs(self.cross_track_m)
        zone = self.max_acceptable_cte_m
        runs = self.straight_runs()
        settled, settling, unsettled = [], [0.0], []
        for run in runs:
            outside = np.flatnonzero(cte[run] > zone)
            first = 0 if outside.size == 0 else outside[-1] + 1
            if first == run.size:
                unsettled.append((int(self.leg[run[0]]),
                                  float(self.time_s[run[-1]] - self.time_s[run[0]])))
                continue
            settled.append(run[first:])
            settling.append(float(self.time_s[run[first]] - self.time_s[run[0]]))
        every = cte[np.concatenate(runs)] if runs else np.zeros(0)
        calm = cte[np.concatenate(settled)] if settled else np.zeros(0)

        def rms(x):
            return float(np.sqrt(np.mean(x ** 2))) if x.size else float("nan")

        return CteStatistics(rms(every), float(np.max(every)) if every.size else float("nan"),
                             rms(calm), calm.size / max(every.size, 1), max(settling),
                             tuple(unsettled))


class StartPose(NamedTuple):
    """Where a kinematic flight starts (wings level).

    Attributes
    ----------
    north_m, east_m : float
        Position, m; home (the origin) by default.
    heading_rad : float or None
        Heading, rad; toward the first waypoint when None.
    """

    north_m: float = 0.0
    east_m: float = 0.0
    heading_rad: float | None = None


def crosswind(mission, speed_mps: float) -> tuple[float, float]:
    """A wind of ``speed_mps`` blowing across the mission's first leg, toward its left,
    ``(north, east)`` m/s."""
    points = getattr(mission, "points", None)
    points = points() if callable(points) else list(mission)
    (n0, e0, _), (n1, e1, _) = points[0], points[1]
    length = math.hypot(n1 - n0, e1 - e0)
    return (speed_mps * (e1 - e0) / length, -speed_mps * (n1 - n0) / length)


def fly_mission(mission, settings: GuidanceSettings | None = None, *,
                wind_mps: tuple[float, float] = (0.0, 0.0), loop: bool = False,
                max_time_s: float | None = None, roll_time_constant_s: float = 0.3,
                start: StartPose | tuple[float, ...] | None = None,
                law: str = "paper") -> KinematicFlight:
    """Fly a mission with the kinematic aircraft and a guidance law (:mod:`guidance.laws`).

    Parameters
    ----------
    mission : Mission or sequence of (north_m, east_m, altitude_m)
        The waypoints.
    settings : GuidanceSettings, optional
        Guidance parameters; the aircraft flies at their ``airspeed_mps``.
    wind_mps : (north, east), optional
        Constant wind, m/s.
    loop : bool, optional
        Repeat the mission; then the flight lasts ``max_time_s``.
    max_time_s : float, optional
        Time limit, s; by default twice the path length over the airspeed plus 300 s.
    roll_time_constant_s : float, optional
        Bank response lag, s.
    start : StartPose or (north, east[, heading]), optional
        Starting position, m, and heading, rad: home, toward the first waypoint, by default.
    law : str, optional
        ``paper`` (the waypoint guidance and its heading loop, the default), ``l1`` or
        ``npfg`` (:func:`guidance.laws.make_guidance`).
    """
    settings = settings if settings is not None else GuidanceSettings()
    guidance = make_guidance(law, mission, settings, loop=loop)
    points = guidance.points
    north0, east0, start_heading_rad = StartPose(*start) if start is not None else StartPose()
    if start_heading_rad is None:
        start_heading_rad = math.atan2(points[0][1] - east0, points[0][0] - north0)
    if max_time_s is None:
        path = sum(leg.length_m for leg in guidance.legs) + math.hypot(
            points[0][0] - north0, points[0][1] - east0)
        max_time_s = 2.0 * path / settings.airspeed_mps + 300.0
    aircraft = KinematicAircraft(north0, east0, points[0][2], start_heading_rad,
                                 airspeed_mps=settings.airspeed_mps,
                                 roll_time_constant_s=roll_time_constant_s,
                                 wind_mps=(wind_mps[0], wind_mps[1]))
    dt = settings.guidance_period_s
    steps = int(round(max_time_s / dt))
    rows = []
    spent = 0.0
    for step in range(steps):
        nav = aircraft.nav_state()
        started = time.perf_counter()
        ref = guidance.update(nav)
        phi_ref = guidance.phi_ref_rad
        spent += time.perf_counter() - started
        rows.append((step * dt, nav.north_m, nav.east_m, nav.heading_rad, aircraft.bank_rad,
                     ref.psi_ref_rad, phi_ref, ref.cross_track_m, int(ref.phase), ref.leg,
                     ref.target))
        if ref.phase is Phase.DONE:
            break
        aircraft.advance(phi_ref, ref.h_ref_m, dt)
    table = np.array(rows)
    ints = table[:, 8:].astype(int)
    return KinematicFlight(*(table[:, j] for j in range(8)), ints[:, 0], ints[:, 1], ints[:, 2],
                           tuple(guidance.reach_events), guidance.done,
                           settings.max_acceptable_cte_m, spent / max(len(rows), 1),
                           guidance.lead_delays_s)
