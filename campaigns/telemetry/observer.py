"""The SIL loop's telemetry hook: pace the wall clock, publish, answer, hand over commands."""

from __future__ import annotations

import math

from campaigns.sil.flight_modes import DEFAULT_LOITER_RADIUS_M, Navigator
from campaigns.telemetry.streams import Pacer, TelemetrySample

__all__ = ["TelemetryObserver"]


class TelemetryObserver:
    """Called by :func:`campaigns.sil.loop.fly` at every log row (10 Hz), and its navigator hook.

    Parameters
    ----------
    link : campaigns.telemetry.VehicleLink
        The open link.
    mission : guidance.mission_files.Mission
        The mission flown.
    speedup : float
        Wall-clock pacing; ``math.inf`` sends as fast as the simulation runs.
    commandable : bool, optional
        The ground station may command the flight (modes, parameters): :meth:`attach`
        gives the SIL loop a :class:`campaigns.sil.flight_modes.Navigator` tuned with the
        link's parameters. Otherwise (a campaign's run) the flight's guidance is left as
        it is, and the flight is exactly the one flown without telemetry.
    battery_energy_j : float, optional
        The battery's full energy, J (the plant's default battery's).
    """

    def __init__(self, link, mission, speedup: float = 1.0, *, commandable: bool = True,
                 battery_energy_j: float | None = None) -> None:
        if battery_energy_j is None:
            from aircraft.battery import BatteryParameters

            battery_energy_j = BatteryParameters().total_energy_j
        self.link = link
        self.mission = mission
        self.pacer = Pacer(speedup) if math.isfinite(speedup) else None
        self.commandable = commandable
        self.battery_energy_j = float(battery_energy_j)
        self.navigator: Navigator | None = None
        self.guidance = None
        self.samples = 0
        self._reached = 0

    def attach(self, guidance, heading):
        """:func:`campaigns.sil.loop.fly`'s navigator hook: the flight starts on the link."""
        self.guidance = guidance
        if not self.commandable:
            self.link.start_flight(self.mission, None)
            return guidance
        navigator = Navigator(guidance, heading, DEFAULT_LOITER_RADIUS_M)
        parameters = self.link.parameters
        navigator.retune(self.link.flight_settings(), parameters.loiter_radius_m())
        self.navigator = navigator
        self.link.start_flight(self.mission, navigator)
        return navigator

    def sample(self, state, reference, phi_ref_rad: float = math.nan) -> TelemetrySample:
        """A :class:`TelemetrySample` from the plant state and the guidance reference."""
        waypoints = self.mission.waypoints
        if self.navigator is not None:
            target = self.navigator.target
            goal_north, goal_east = self.navigator.goal()
        else:
            target = min(max(reference.target, 0), len(waypoints) - 1)
            goal_north, goal_east = waypoints[target].north_m, waypoints[target].east_m
        d_north, d_east = goal_north - state.north_m, goal_east - state.east_m
        return TelemetrySample(
            time_s=state.time_s,
            lat_deg=state.lat_deg, lon_deg=state.lon_deg,
            altitude_amsl_m=self.mission.home_altitude_m + state.h_m,
            altitude_relative_m=state.h_m,
            v_north_mps=state.v_north_mps, v_east_mps=state.v_east_mps,
            v_down_mps=state.v_down_mps,
            phi_rad=state.phi_rad, theta_rad=state.theta_rad, psi_rad=state.psi_rad,
            p_radps=state.p_radps, q_radps=state.q_radps, r_radps=state.r_radps,
            airspeed_mps=state.airspeed_mps, throttle=state.throttle,
            battery_voltage_v=state.battery_voltage_v,
            battery_current_a=state.battery_current_a,
            battery_remaining_pct=state.battery_soc_pct,
            battery_consumed_j=(100.0 - state.battery_soc_pct) / 100.0 * self.battery_energy_j,
            phi_ref_rad=0.0 if math.isnan(phi_ref_rad) else phi_ref_rad,
            psi_ref_rad=reference.psi_ref_rad,
            target_bearing_rad=math.atan2(d_east, d_north),
            waypoint_distance_m=math.hypot(d_north, d_east),
            altitude_error_m=reference.h_ref_m - state.h_m,
            airspeed_error_mps=reference.u_ref_mps - state.airspeed_mps,
            cross_track_m=reference.cross_track_m,
            active_waypoint=target,
            battery_energy_j=self.battery_energy_j,
        )

    def __call__(self, state, reference, output, phi_ref_rad: float = math.nan) -> None:
        if self.pacer is not None:
            self.pacer.wait(state.time_s)
        events = self.guidance.reach_events if self.guidance is not None else ()
        last = len(self.mission.waypoints) - 1
        while self._reached < len(events):
            event = events[self._reached]
            self._reached += 1
            self.link.item_reached(event.waypoint, event.waypoint == last and reference.done)
        self.link.publish(self.sample(state, reference, phi_ref_rad))
        if self.navigator is not None:
            self.link.failsafes.check(state.battery_soc_pct)
        self.samples += 1
