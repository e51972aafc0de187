"""Fly the simulated MH850 as a vehicle a ground station watches and commands.

    python -m campaigns.fly --mavlink udpout:127.0.0.1:14550                   # wait for missions
    python -m campaigns.fly --mavlink udpout:127.0.0.1:14550 --scenario urban  # fly a named one

Without ``--scenario`` the vehicle sends heartbeats and waits until a ground station uploads
a mission (QGroundControl: Plan view, Upload; MAVProxy: ``wp load FILE``), flies it, and
waits for the next one. The ground station can change modes (AUTO, RTL, LOITER, GUIDED),
parameters and the target waypoint in flight (see ``campaigns.telemetry``). The wall clock
follows simulated time (``--speedup 1``) unless told otherwise. A failed flight is
reported and the vehicle waits for another mission.

Exit 0 after ``--missions`` flights that ended normally (without a limit: when the wait for
the next mission times out after a flight that ended normally), 1 when the wait times out
before that or the process is interrupted, 2 for bad input.
"""

from __future__ import annotations

import argparse
import math
import sys

from campaigns.cli import OneLineParser, fail, positive_float
from campaigns.settings import DEFAULT_SENSING, SENSING
from guidance.laws import GUIDANCE_LAWS

__all__ = ["build_parser", "main"]

PROG = "campaigns.fly"


def build_parser() -> argparse.ArgumentParser:
    parser = OneLineParser(prog=PROG, description=__doc__,
                           formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--mavlink", required=True, metavar="URL",
                        help="pymavlink connection: udpout:HOST:PORT, udpin:HOST:PORT, tcp:HOST:PORT")
    parser.add_argument("--scenario", help="landslide, paddy, urban or a mission file, flown "
                        "first; omitted: wait for a mission upload")
    pace = parser.add_mutually_exclusive_group()
    pace.add_argument("--realtime", action="store_true", help="wall clock = sim time (default)")
    pace.add_argument("--speedup", type=positive_float, default=1.0, help="sim seconds per wall second")
    parser.add_argument("--controller", choices=("smpc", "lqmpc"), default="smpc")
    parser.add_argument("--autopilot", choices=("python", "pil"), default="python",
                        help="where the SMPC's step runs: python (default) or pil, the "
                             "generated C on the simulated AVR")
    parser.add_argument("--sensing", choices=SENSING, default=DEFAULT_SENSING,
                        help="what the autopilot reads: estimated (the EKF on the sensor "
                             "models, default) or ideal (the true state)")
    parser.add_argument("--guidance", choices=GUIDANCE_LAWS, default="paper",
                        help="lateral guidance law in AUTO (paper; l1: ArduPlane, npfg: PX4)")
    parser.add_argument("--seed", type=int, default=0, help="turbulence seed of the flights")
    parser.add_argument("--wind", type=float, default=0.0, help="steady wind, m/s (0)")
    parser.add_argument("--max-sim-time", type=float, default=0.0,
                        help="end each flight after this many simulated seconds "
                             "(0: 4500 s, about the battery's endurance)")
    parser.add_argument("--missions", type=int, default=None,
                        help="exit after this many flights ended normally (default: 1 with "
                             "--scenario, 0 = keep serving without)")
    parser.add_argument("--no-home-item", action="store_true",
                        help="missions without home as item 0 (MAVLink's default, what "
                             "QGroundControl sends a generic vehicle); default: item 0 is "
                             "home, as ArduPilot, MAVProxy and Mission Planner have it")
    parser.add_argument("--wait-timeout", type=positive_float, default=600.0,
                        help="seconds to wait for each mission upload before exiting (600)")
    parser.add_argument("--config", metavar="FILE",
                        help="fly with the [plant], [guidance], [smpc] and [qp] tables (and "
                             "the turbulence) of a campaign.toml; the flags above set the rest")
    return parser


def _check_args(args) -> None:
    """One line and exit 2 for a number out of its range."""
    if args.seed < 0:
        fail(f"{PROG}: --seed must be >= 0")
    if not (math.isfinite(args.max_sim_time) and args.max_sim_time >= 0):
        fail(f"{PROG}: --max-sim-time must be >= 0")
    if not (math.isfinite(args.wind) and abs(args.wind) <= 20):
        fail(f"{PROG}: --wind must be within +-20 m/s")
    if args.missions is not None and args.missions < 0:
        fail(f"{PROG}: --missions must be >= 0")


def _check_pil(tables, controller: str) -> None:
    """The chip's settings, checked before the vehicle starts (exit 2 with one line)."""
    import dataclasses

    from campaigns.settings import CampaignSettings, SettingsError

    base = tables or CampaignSettings(scenario="check", mission_path="")
    try:
        dataclasses.replace(base, controller=controller, autopilot="pil")
    except SettingsError as error:
        fail(f"{PROG}: error: {error}")


def main(argv: list[str] | None = None, autopilot_for=None) -> int:
    """Run the vehicle; returns the exit status. ``autopilot_for(settings, spec)`` may give
    the autopilot of a flight instead of ``--controller``'s (None: the controller's), for
    tests (:class:`campaigns.telemetry.vehicle.Vehicle`)."""
    args = build_parser().parse_args(argv)
    _check_args(args)
    speedup = 1.0 if args.realtime else args.speedup

    from campaigns.scenarios import ScenarioError, resolve_scenario
    from campaigns.sil.loop import mission_for
    from campaigns.telemetry.vehicle import DEFAULT_FLIGHT_LIMIT_S, Vehicle, VehicleOptions
    from guidance.mission_files import MissionFileError

    first, wind_to_deg = None, 0.0
    if args.scenario:
        try:
            scenario = resolve_scenario(args.scenario)
            first = mission_for(str(scenario.path))
        except (ScenarioError, MissionFileError, OSError) as error:
            fail(f"{PROG}: {error}")
        wind_to_deg = scenario.wind_to_deg
    tables = None
    if args.config:
        from campaigns.settings import SettingsError, load_campaign

        try:
            tables = load_campaign(args.config)
        except SettingsError as error:
            fail(f"{PROG}: error: {error}")
    if args.autopilot == "pil":
        _check_pil(tables, args.controller)
    wanted = args.missions if args.missions is not None else (1 if first is not None else 0)
    options = VehicleOptions(controller=args.controller, guidance=args.guidance,
                             speedup=speedup, seed=args.seed,
                             wind_mps=args.wind, wind_to_deg=wind_to_deg,
                             max_sim_time_s=args.max_sim_time or DEFAULT_FLIGHT_LIMIT_S,
                             home_item=not args.no_home_item, tables=tables,
                             autopilot=args.autopilot, sensing=args.sensing)
    try:
        vehicle = Vehicle(args.mavlink, options, autopilot_for)
    except Exception as error:  # noqa: BLE001 - pymavlink raises bare exceptions for bad URLs
        fail(f"{PROG}: cannot open --mavlink {args.mavlink}: {error}")

    flown_ok, last_ok = 0, False
    try:
        while wanted == 0 or flown_ok < wanted:
            if first is not None:
                mission, name, path = first, args.scenario, str(scenario.path)
                first = None
            else:
                print(f"waiting for a mission upload on {args.mavlink} ...", flush=True)
                mission = vehicle.wait_for_mission(args.wait_timeout)
                if mission is None:
                    print(f"{PROG}: no mission uploaded within {args.wait_timeout:g} s "
                          f"({flown_ok} flights ended normally)", file=sys.stderr)
                    return 0 if wanted == 0 and last_ok else 1
                print(f"mission received: {len(mission.waypoints)} waypoints, "
                      f"{mission.path_length_m:.0f} m", flush=True)
                name, path = "uploaded", None
            report = vehicle.fly(mission, name, path)
            last_ok = report.ok
            link = vehicle.link
            if report.ok:
                flown_ok += 1
                print(f"{report.text}; {report.wall_s:.1f} s wall; telemetry samples "
                      f"{report.samples}, messages received {link.received}, send errors "
                      f"{link.send_errors}", flush=True)
            else:
                print(f"{PROG}: {report.text}", file=sys.stderr, flush=True)
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 1
    finally:
        vehicle.close()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
