"""Fly one simulated MH850 flight with MAVLink telemetry, for a ground station to watch.

    python -m campaigns.fly --mavlink udpout:127.0.0.1:14550                   # wait for a mission
    python -m campaigns.fly --mavlink udpout:127.0.0.1:14550 --scenario urban  # fly a named one

Without ``--scenario`` the vehicle sends heartbeats and waits until a ground station uploads
a mission (QGroundControl: Plan view, Upload), then flies it. The wall clock follows simulated
time (``--speedup 1``) unless told otherwise. Exit 0 when the flight ended normally, 1 when
it failed or no mission came, 2 for bad input.
"""

from __future__ import annotations

import argparse
import math
import sys
import tempfile
import time
from pathlib import Path

from aircraft.cli import OneLineParser, fail, positive_float

__all__ = ["TelemetryObserver", "main"]

_BATTERY_ENERGY_J = 5.0 * 3600.0 * 7.4


class TelemetryObserver:
    """The SIL loop's 10 Hz hook: pace the wall clock, publish, answer the ground station.

    Parameters
    ----------
    link : campaigns.telemetry.VehicleLink
        The open link.
    mission : guidance.mission_files.Mission
        The mission flown (for waypoint distance and bearing).
    speedup : float
        Wall-clock pacing; ``math.inf`` sends as fast as the simulation runs.
    """

    def __init__(self, link, mission, speedup: float = 1.0) -> None:
        from campaigns.telemetry import Pacer

        self.link = link
        self.mission = mission
        self.pacer = Pacer(speedup) if math.isfinite(speedup) else None
        self.samples = 0

    def sample(self, state, reference, phi_ref_rad: float = math.nan):
        """A :class:`campaigns.telemetry.TelemetrySample` from the plant state and the
        guidance reference."""
        from campaigns.telemetry import TelemetrySample

        waypoints = self.mission.waypoints
        target = min(max(reference.target, 0), len(waypoints) - 1)
        w = waypoints[target]
        d_north, d_east = w.north_m - state.north_m, w.east_m - state.east_m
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
            battery_consumed_j=(100.0 - state.battery_soc_pct) / 100.0 * _BATTERY_ENERGY_J,
            phi_ref_rad=0.0 if math.isnan(phi_ref_rad) else phi_ref_rad,
            psi_ref_rad=reference.psi_ref_rad,
            target_bearing_rad=math.atan2(d_east, d_north),
            waypoint_distance_m=math.hypot(d_north, d_east),
            altitude_error_m=reference.h_ref_m - state.h_m,
            airspeed_error_mps=reference.u_ref_mps - state.airspeed_mps,
            cross_track_m=reference.cross_track_m,
            active_waypoint=target,
        )

    def __call__(self, state, reference, output, phi_ref_rad: float = math.nan) -> None:
        if self.pacer is not None:
            self.pacer.wait(state.time_s)
        self.link.publish(self.sample(state, reference, phi_ref_rad))
        self.samples += 1


def build_parser() -> argparse.ArgumentParser:
    parser = OneLineParser(prog="campaigns.fly", description=__doc__,
                           formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--mavlink", required=True, metavar="URL",
                        help="pymavlink connection: udpout:HOST:PORT, udpin:HOST:PORT, tcp:HOST:PORT")
    parser.add_argument("--scenario", help="landslide, paddy, urban or a mission file; "
                        "omitted: wait for a mission upload")
    pace = parser.add_mutually_exclusive_group()
    pace.add_argument("--realtime", action="store_true", help="wall clock = sim time (default)")
    pace.add_argument("--speedup", type=positive_float, default=1.0, help="sim seconds per wall second")
    parser.add_argument("--controller", choices=("smpc", "lqmpc"), default="smpc")
    parser.add_argument("--seed", type=int, default=0, help="turbulence seed of the flight")
    parser.add_argument("--wind", type=float, default=0.0, help="steady wind, m/s (0)")
    parser.add_argument("--max-sim-time", type=float, default=0.0,
                        help="stop after this many simulated seconds (0: mission end)")
    parser.add_argument("--wait-timeout", type=positive_float, default=600.0,
                        help="seconds to wait for a mission upload (600)")
    return parser


def _wait_for_upload(link, timeout_s: float):
    deadline = time.monotonic() + timeout_s
    next_beat = 0.0
    while time.monotonic() < deadline:
        now = time.monotonic()
        if now >= next_beat:
            link.heartbeat()
            next_beat = now + 1.0
        link.poll()
        if link.uploaded is not None:
            return link.uploaded
        time.sleep(0.01)
    return None


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    if args.seed < 0:
        fail("campaigns.fly: --seed must be >= 0")
    if not (math.isfinite(args.max_sim_time) and args.max_sim_time >= 0):
        fail("campaigns.fly: --max-sim-time must be >= 0")
    if not (math.isfinite(args.wind) and abs(args.wind) <= 20):
        fail("campaigns.fly: --wind must be within +-20 m/s")
    speedup = 1.0 if args.realtime else args.speedup

    from campaigns.montecarlo import RunSpec
    from campaigns.scenarios import ScenarioError, resolve_scenario
    from campaigns.settings import CampaignSettings
    from campaigns.sil import fly, guidance_settings_for, mission_for
    from campaigns.telemetry import ParameterTable, VehicleLink
    from guidance.mission_files import MissionFileError, write_plan

    mission, wind_to_deg = None, 0.0
    if args.scenario:
        try:
            scenario = resolve_scenario(args.scenario)
            mission = mission_for(str(scenario.path))
        except (ScenarioError, MissionFileError, OSError) as error:
            fail(f"campaigns.fly: {error}")
        wind_to_deg = scenario.wind_to_deg
    guidance = guidance_settings_for(13.5)
    parameters = ParameterTable.for_guidance(guidance.proximity_radius_m, guidance.airspeed_mps,
                                             guidance.max_acceptable_cte_m)
    parameters.writable = False  # the SIL loop's guidance is built from its own settings
    try:
        link = VehicleLink(args.mavlink, mission, parameters)
    except Exception as error:  # pymavlink raises bare exceptions for bad URLs
        fail(f"campaigns.fly: cannot open --mavlink {args.mavlink}: {error}")

    with tempfile.TemporaryDirectory(prefix="mh850-fly-") as tmp:
        if mission is None:
            print(f"waiting for a mission upload on {args.mavlink} ...", flush=True)
            mission = _wait_for_upload(link, args.wait_timeout)
            if mission is None:
                print(f"campaigns.fly: no mission uploaded within {args.wait_timeout:g} s",
                      file=sys.stderr)
                return 1
            print(f"mission received: {len(mission.waypoints)} waypoints, "
                  f"{mission.path_length_m:.0f} m", flush=True)
            path = Path(tmp) / "uploaded.plan"
            write_plan(mission, path)
            scenario_name, mission_path = "uploaded", str(path)
            link.mission = mission
        else:
            scenario_name, mission_path = args.scenario, str(scenario.path)
        link.accept_uploads = False
        settings = CampaignSettings(scenario=scenario_name, mission_path=mission_path,
                                    controller=args.controller,
                                    controller_dt_s=0.1 if args.controller == "smpc" else 0.01,
                                    seed=args.seed, runs=1, uncertainty=0.0,
                                    wind_max_mps=abs(args.wind), wind_to_deg=wind_to_deg,
                                    max_sim_time_s=args.max_sim_time)
        spec = RunSpec(index=0, seed=args.seed, mass_scale=1.0, speed_scale=1.0,
                       inertia_scale=1.0, wind_mps=args.wind, wind_to_deg=wind_to_deg,
                       turbulence_seed=args.seed + 1)
        observer = TelemetryObserver(link, mission, speedup)
        started = time.monotonic()
        try:
            flight = fly(settings, spec, observer=observer)
        except KeyboardInterrupt:
            print("interrupted", file=sys.stderr)
            return 1
        except Exception as error:  # the flight failed (e.g. the plant diverged)
            print(f"campaigns.fly: flight failed: {error}", file=sys.stderr)
            return 1
        finally:
            link.close()
    log = flight.log
    print(f"flown {log['time_s'][-1]:.1f} s in {time.monotonic() - started:.1f} s wall; "
          f"waypoints reached {int(log['waypoints_reached'][-1])}/{len(mission.waypoints)}; "
          f"battery {log['battery_soc_pct'][-1]:.1f} %; telemetry samples {observer.samples}, "
          f"messages received {link.received}, send errors {link.send_errors}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
