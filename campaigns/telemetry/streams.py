"""What the telemetry reports of one instant, and the wall-clock pacing of a flight."""

from __future__ import annotations

import time
from dataclasses import dataclass

__all__ = ["Pacer", "TelemetrySample"]


@dataclass(frozen=True, slots=True)
class TelemetrySample:
    """What the telemetry reports of one instant, SI (the SIL loop fills it at 10 Hz).

    ``target_bearing_rad`` and ``waypoint_distance_m`` are to where the aircraft is going:
    the active waypoint in the mission, the circle's centre in the other modes;
    ``cross_track_m`` is the guidance's (the radial error on a circle);
    ``active_waypoint`` is the mission's waypoint index (-1 for none);
    ``battery_energy_j`` the battery's full energy (``battery_remaining_pct`` is of it).
    """

    time_s: float
    lat_deg: float
    lon_deg: float
    altitude_amsl_m: float
    altitude_relative_m: float
    v_north_mps: float
    v_east_mps: float
    v_down_mps: float
    phi_rad: float
    theta_rad: float
    psi_rad: float
    p_radps: float
    q_radps: float
    r_radps: float
    airspeed_mps: float
    throttle: float
    battery_voltage_v: float
    battery_current_a: float
    battery_remaining_pct: float
    battery_consumed_j: float
    phi_ref_rad: float
    psi_ref_rad: float
    target_bearing_rad: float
    waypoint_distance_m: float
    altitude_error_m: float
    airspeed_error_mps: float
    cross_track_m: float
    active_waypoint: int
    battery_energy_j: float


class Pacer:
    """Keeps the wall clock ``speedup`` times faster than simulated time (1 = real time).

    It only ever sleeps to hold the pace: a slow or absent ground station cannot slow the
    flight, since every send is non-blocking.
    """

    def __init__(self, speedup: float) -> None:
        if not speedup > 0.0:
            raise ValueError("speedup must be positive")
        self.speedup = speedup
        self._wall0: float | None = None

    def wait(self, sim_time_s: float) -> None:
        """Sleep until the wall clock reaches simulated time ``sim_time_s``."""
        now = time.monotonic()
        if self._wall0 is None:
            self._wall0 = now - sim_time_s / self.speedup
            return
        delay = self._wall0 + sim_time_s / self.speedup - now
        if delay > 0.0:
            time.sleep(delay)
