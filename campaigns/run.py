"""``python -m campaigns.run SCENARIO --runs N``: a Monte Carlo SIL campaign.

Writes ``OUT/campaign.toml`` (the settings), ``OUT/runs/run_NNN.csv`` (10 Hz log) and
``run_NNN.json`` (drawn parameters, status, metrics) per run, ``OUT/summary.json``,
``OUT/guarantee.json`` (the chance-constraint check of
:mod:`campaigns.experiments.violations`, when a
run completed) and ``OUT/figures/*.png``. Rerunning with the same ``--out`` skips the runs
already complete.

Exit status: 0 when every run completed, 1 when any failed (all files still written),
2 for bad input (one line on stderr, nothing written).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from campaigns.scenarios import MISSIONS, ScenarioError, check_mission_file, resolve_scenario
from campaigns.settings import (AUTOPILOTS, CONTROLLERS, GUIDANCE_LAWS, SENSING,
                                CampaignSettings, SettingsError, load_campaign)

__all__ = ["main", "build_parser"]

PROG = "campaigns.run"
_MAVLINK_SCHEMES = ("udpout:", "udpin:", "udp:", "udpbcast:", "tcp:", "tcpin:")


from campaigns.cli import RaisingParser as _Parser  # noqa: E402
from campaigns.cli import UsageError  # noqa: E402,F401 - raised for bad input, exit 2
from campaigns.cli import output_folder  # noqa: E402


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog=f"python -m {PROG}", description=__doc__.split("\n\n")[0])
    p.add_argument("scenario", nargs="?",
                   help=f"{' | '.join(MISSIONS)} | path to a .plan / .waypoints file")
    p.add_argument("--runs", type=int, default=None, help="Monte Carlo runs (default 20)")
    p.add_argument("--controller", choices=tuple(CONTROLLERS), default=None,
                   help="autopilot (default smpc)")
    p.add_argument("--controller-dt", type=float, default=None, metavar="S",
                   help="autopilot period in s (default: the controller's own, "
                        "smpc 0.1, lqmpc 0.01)")
    p.add_argument("--autopilot", choices=AUTOPILOTS, default=None,
                   help="where the SMPC's step runs: python (default) or pil, the generated "
                        "C on the simulated AVR (processor-in-the-loop)")
    p.add_argument("--sensing", choices=SENSING, default=None,
                   help="what the autopilot reads: ideal (the true state, default) or "
                        "estimated (the EKF on the sensor models)")
    p.add_argument("--gps-outage", type=float, nargs=2, default=None,
                   metavar=("START_S", "DURATION_S"),
                   help="no GPS fix from START_S for DURATION_S (with --sensing estimated)")
    p.add_argument("--sensor-fault", action="append", default=None, metavar="FAULT",
                   help="a sensor fault of the estimated sensing, e.g. 'airspeed_stuck 300', "
                        "'airspeed_bias 300 2.0', 'gyro_bias 300 0.01' (repeatable)")
    p.add_argument("--guidance", choices=GUIDANCE_LAWS, default=None,
                   help="lateral guidance law (default paper; l1: ArduPlane, npfg: PX4)")
    p.add_argument("--seed", type=int, default=None, help="campaign seed (default 0)")
    p.add_argument("--workers", type=int, default=0,
                   help="worker processes (0: all cores)")
    p.add_argument("--dask", metavar="ADDRESS", default=None,
                   help="run on an existing Dask scheduler, e.g. tcp://host:8786")
    p.add_argument("--out", metavar="DIR", default=None,
                   help="output folder (default results/<scenario>-<controller>-<UTC time>)")
    p.add_argument("--uncertainty", type=float, default=None,
                   help="half-width of the mass/speed/inertia factors (default 0.3)")
    p.add_argument("--wind-max", type=float, default=None, metavar="MPS",
                   help="wind intensity drawn in +-MPS (default 1.0)")
    p.add_argument("--wind-direction", type=float, default=None, metavar="DEG",
                   help="wind toward DEG clockwise from north (default: the mission's)")
    p.add_argument("--turbulence", type=float, default=None, metavar="W20",
                   help="Dryden turbulence intensity, wind speed at 20 ft in m/s "
                        "(default 1.0; 0 or --no-turbulence: steady wind only)")
    p.add_argument("--no-turbulence", action="store_true", help="steady wind only")
    p.add_argument("--max-sim-time", type=float, default=None, metavar="S",
                   help="stop each run at S simulated seconds (default 0: mission end)")
    p.add_argument("--known-mass-scale", action="store_true",
                   help="the SMPC's trim is scheduled at each run's true mass (the operator "
                        "weighs the aircraft); default: the autopilot is told nothing of it")
    p.add_argument("--no-plots", action="store_true", help="skip the figures")
    p.add_argument("--mavlink", metavar="URL", default=None,
                   help="stream every run over MAVLink 2, run i as system i + 1, e.g. "
                        "udpout:127.0.0.1:14550 (a listening udpin/tcpin address: port + i "
                        "for run i; see campaigns.telemetry)")
    pace = p.add_mutually_exclusive_group()
    pace.add_argument("--realtime", action="store_true",
                      help="with --mavlink: the runs follow the wall clock (the default)")
    pace.add_argument("--speedup", type=float, default=None, metavar="X",
                      help="with --mavlink: the runs fly X times faster than real time")
    p.add_argument("--config", metavar="TOML", default=None,
                   help="take the settings from a campaign.toml: its [campaign], [plant], "
                        "[guidance], [smpc] and [qp] tables (flags given override it)")
    return p


def _settings_from_args(args: argparse.Namespace) -> CampaignSettings:
    base: dict = {}
    if args.config is not None:
        base = load_campaign(args.config).__dict__.copy()
        if args.scenario is not None:
            raise UsageError("give either SCENARIO or --config, not both")
    elif args.scenario is None:
        raise UsageError("missing SCENARIO (landslide, paddy, urban or a mission file)")
    if args.scenario is not None:
        scenario = resolve_scenario(args.scenario)
        base.update(scenario=scenario.name, mission_path=str(scenario.path),
                    wind_to_deg=scenario.wind_to_deg)
    elif not Path(base["mission_path"]).is_file():
        raise UsageError(f"{args.config}: mission_path {base['mission_path']} is missing")
    overrides = {"runs": args.runs, "controller": args.controller, "seed": args.seed,
                 "uncertainty": args.uncertainty, "wind_max_mps": args.wind_max,
                 "wind_to_deg": args.wind_direction, "max_sim_time_s": args.max_sim_time,
                 "controller_dt_s": args.controller_dt, "guidance": args.guidance,
                 "turbulence_w20_mps": args.turbulence, "autopilot": args.autopilot,
                 "sensing": args.sensing,
                 "gps_outage_s": None if args.gps_outage is None else tuple(args.gps_outage),
                 "sensor_faults": None if args.sensor_fault is None else tuple(args.sensor_fault)}
    base.update({k: v for k, v in overrides.items() if v is not None})
    if args.no_turbulence:
        base["turbulence_w20_mps"] = 0.0
    if args.known_mass_scale:
        base["known_mass_scale"] = True
    if args.controller_dt is None and (args.controller is not None or "controller_dt_s"
                                       not in base):
        base["controller_dt_s"] = CONTROLLERS[base.get("controller", "smpc")]
    return CampaignSettings(**base)


def _check_mavlink(url: str, runs: int) -> None:
    """Every run needs its own system id (1..250) and, on a listening address, a port."""
    from campaigns.telemetry import url_for_run

    if runs > 250:
        raise UsageError(f"--mavlink: each run is a system id 1..250, so at most 250 runs "
                         f"(got {runs})")
    try:
        url_for_run(url, runs - 1)
    except ValueError as exc:
        raise UsageError(f"--mavlink {exc}") from None


def _check_resume(out: Path, settings: CampaignSettings) -> None:
    """A folder that holds a campaign already must hold this one (it is resumed)."""
    toml = out / "campaign.toml"
    if toml.exists():
        try:
            previous = load_campaign(toml)
        except SettingsError as exc:
            raise UsageError(f"cannot resume: {exc}") from None
        conflicts = settings.resume_conflicts(previous)
        if conflicts:
            name = conflicts[0]
            raise UsageError(
                f"--out {out} holds a campaign with {name} = {previous.flat()[name]!r}, "
                f"not {settings.flat()[name]!r}: use another --out"
            )


def _connect_dask(address: str):
    try:
        from distributed import Client
    except ImportError:
        raise UsageError("--dask needs dask[distributed] installed") from None
    try:
        return Client(address, timeout="10s")
    except Exception as exc:  # noqa: BLE001 - any connection problem is the user's address
        raise UsageError(f"--dask {address}: cannot connect ({type(exc).__name__})") from None


def main(argv: list[str] | None = None) -> int:
    """Run the CLI; returns the exit status."""
    parser = build_parser()
    client = None
    try:
        args = parser.parse_args(argv)
        if args.workers < 0:
            raise UsageError(f"--workers: expected an integer >= 0, got {args.workers}")
        if args.dask is not None and "://" not in args.dask:
            raise UsageError(f"--dask {args.dask!r}: expected an address like tcp://host:8786")
        if args.mavlink is not None and not args.mavlink.startswith(_MAVLINK_SCHEMES):
            raise UsageError(f"--mavlink {args.mavlink!r}: expected a pymavlink address "
                             "such as udpout:127.0.0.1:14550, udpin:0.0.0.0:14550, tcp:host:port")
        if args.speedup is not None and not (args.speedup > 0):
            raise UsageError(f"--speedup: expected a factor > 0, got {args.speedup}")
        if args.mavlink is None and (args.speedup is not None or args.realtime):
            raise UsageError("--realtime and --speedup pace the --mavlink run: give --mavlink")
        settings = _settings_from_args(args)
        if args.mavlink is not None:
            _check_mavlink(args.mavlink, settings.runs)
        check_mission_file(settings.mission_path)
        out = output_folder(args.out, f"{settings.scenario}-{settings.controller}")
        _check_resume(out, settings)
        if args.dask is not None:
            client = _connect_dask(args.dask)
    except (UsageError, SettingsError, ScenarioError) as exc:
        print(f"{PROG}: error: {exc}", file=sys.stderr)
        return 2

    from campaigns.sil.flight_log import atomic_write_text
    from campaigns.runner import TelemetryRequest, run_campaign

    try:
        out.mkdir(parents=True, exist_ok=True)
        atomic_write_text(out / "campaign.toml", settings.to_toml())
        print(f"{PROG}: {settings.runs} runs of {settings.scenario} with "
              f"{settings.controller} at {settings.controller_dt_s} s -> {out}",
              file=sys.stderr)
        telemetry = (TelemetryRequest(args.mavlink, args.speedup or 1.0)
                     if args.mavlink is not None else None)
        result = run_campaign(settings, out, workers=args.workers, dask_client=client,
                              telemetry=telemetry)
    except KeyboardInterrupt as stop:
        from campaigns.records import completed_indices
        from campaigns.stopping import exit_code_of

        kept = len(completed_indices(out, settings.runs))
        print(f"{PROG}: stopped by {getattr(stop, 'signal_name', 'SIGINT')}; {kept} of "
              f"{settings.runs} runs kept in {out}: rerun with --out {out} to resume",
              file=sys.stderr)
        return exit_code_of(stop)
    finally:
        if client is not None:
            client.close()
    agg = result.summary["aggregate"]
    if agg["completed"]:
        from campaigns.experiments.violations import GuaranteeInputError, write_guarantee

        try:
            print(f"{PROG}: wrote {write_guarantee(out)}", file=sys.stderr)
        except GuaranteeInputError as exc:  # the runs are on disk; only the check is missing
            print(f"{PROG}: warning: no guarantee.json: {exc}", file=sys.stderr)
    if not args.no_plots:
        from campaigns.figures import campaign_figures

        for path in campaign_figures(out, settings):
            print(f"{PROG}: wrote {path}", file=sys.stderr)
    if agg["completed"]:
        from campaigns.sil.loop_steps import describe_shares

        print(f"{PROG}: {describe_shares(agg['loop_step_shares'])}", file=sys.stderr)
    print(f"{PROG}: {agg['completed']}/{agg['runs']} runs completed "
          f"({result.skipped} already on disk); summary in {out / 'summary.json'}",
          file=sys.stderr)
    return 0 if result.all_completed else 1


if __name__ == "__main__":
    sys.exit(main())
