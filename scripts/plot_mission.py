#!/usr/bin/env python3
"""Plot a mission and the kinematic aircraft's track over it; print the flight's figures.

    python scripts/plot_mission.py MISSION [--out FILE.png] [--wind MPS ...] [--loop]

MISSION is ``landslide``, ``paddy`` or ``urban`` (the files in ``campaigns/``) or a path to
a ``.plan`` or ``QGC WPL 110`` file. The kinematic aircraft (constant airspeed, first-order
roll, coordinated turns) flies it with the waypoint guidance and the heading loop, once per
``--wind`` value (a crosswind on the first leg, m/s; default 0 and 1). The figure shows the
planned path and the tracks in metres east and north of home; one line per flight on
stdout gives the waypoints, path length, time at the cruise airspeed and the CTE figures.

Exit status 0, or 2 with one line on stderr for a malformed mission or bad arguments.
"""

from __future__ import annotations

import sys
from pathlib import Path

_ROOT = Path(__file__).resolve().parent.parent

from campaigns.cli import OneLineParser
from campaigns.config import SettingsError as FileError
from campaigns.config import load_settings
from guidance.kinematic import crosswind, fly_mission
from guidance.mission_files import MissionFileError, load_mission
from guidance.settings import GuidanceSettings, SettingsError

PROG = "plot_mission.py"
MISSIONS = ("landslide", "paddy", "urban")


def mission_path(text: str) -> Path:
    """The file of a mission name, or the path given."""
    if text in MISSIONS:
        return _ROOT / "campaigns" / f"{text}.plan"
    return Path(text)


def plot_flights(mission, flights, out: Path, title: str) -> Path:
    """Draw the planned path and each flight's track; write ``out`` (PNG)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    east = [w.east_m for w in mission.waypoints]
    north = [w.north_m for w in mission.waypoints]
    fig, ax = plt.subplots(figsize=(8, 8), dpi=110)
    ax.plot(east, north, "-", color="tab:red", lw=1.6, label="planned path", zorder=3)
    ax.plot(east, north, "o", color="tab:red", ms=3.5, zorder=4)
    for index in (0, len(east) - 1):
        ax.annotate(f"WP{index}", (east[index], north[index]), textcoords="offset points",
                    xytext=(4, 4), fontsize=8, color="tab:red")
    colours = ("tab:blue", "tab:orange", "tab:green", "tab:purple")
    for (label, flight), colour in zip(flights, colours, strict=False):
        ax.plot(flight.east_m, flight.north_m, "-", color=colour, lw=0.9, label=label,
                zorder=2)
    ax.plot([0], [0], "k^", ms=7, label="home", zorder=5)
    ax.set_xlabel("east of home [m]")
    ax.set_ylabel("north of home [m]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, lw=0.4, alpha=0.6)
    ax.legend(loc="best", fontsize=8)
    ax.set_title(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(out)
    plt.close(fig)
    return out


def summary_line(name: str, mission, flight, wind: float, settings: GuidanceSettings) -> str:
    """One line of figures for a flight."""
    stats = flight.cte_statistics()
    length = mission.path_length_m
    passed = sum(event.passed for event in flight.reach_events)
    return (f"{name}: {len(mission.waypoints)} waypoints, path {length:.0f} m, "
            f"{length / settings.airspeed_mps:.0f} s at {settings.airspeed_mps} m/s; "
            f"crosswind {wind:g} m/s: flown in {flight.duration_s:.0f} s, "
            f"{len(flight.reach_events)} reached ({passed} by the finish line), "
            f"CTE on straights RMS {stats.rms_m:.2f} m, max {stats.max_m:.1f} m; "
            f"inside the {settings.max_acceptable_cte_m:g} m zone after at most "
            f"{stats.max_settling_s:.0f} s per straight, "
            f"{100 * stats.settled_fraction:.0f} % of straight time, RMS there "
            f"{stats.settled_rms_m:.2f} m")


def main(argv: list[str] | None = None) -> int:
    parser = OneLineParser(prog=PROG, description=__doc__.split("\n\n")[0])
    parser.add_argument("mission", help="landslide | paddy | urban | path to a mission file")
    parser.add_argument("--out", type=Path, default=None,
                        help="PNG to write (default: MISSION_track.png here)")
    parser.add_argument("--wind", type=float, nargs="+", default=[0.0, 1.0], metavar="MPS",
                        help="crosswind on the first leg, m/s, one flight each")
    parser.add_argument("--loop", action="store_true",
                        help="repeat the mission (flies twice its nominal time)")
    parser.add_argument("--settings", type=Path, default=None, metavar="TOML",
                        help="guidance settings file: a [guidance] table of "
                             "GuidanceSettings fields")
    args = parser.parse_args(argv)
    path = mission_path(args.mission)
    try:
        settings = (load_settings(args.settings, GuidanceSettings, "guidance")
                    if args.settings else GuidanceSettings())
        mission = load_mission(path, min_leg_m=settings.proximity_radius_m)
    except (MissionFileError, SettingsError, FileError) as exc:
        print(f"{PROG}: error: {exc}", file=sys.stderr)
        return 2
    name = args.mission if args.mission in MISSIONS else path.stem
    out = args.out if args.out is not None else Path(f"{name}_track.png")
    if out.suffix.lower() != ".png":
        print(f"{PROG}: error: --out {out}: expected a .png file", file=sys.stderr)
        return 2
    if not out.parent.is_dir():
        print(f"{PROG}: error: --out {out}: folder {out.parent} does not exist", file=sys.stderr)
        return 2
    flights = []
    max_time = 2.0 * mission.path_length_m / settings.airspeed_mps if args.loop else None
    for wind in args.wind:
        flight = fly_mission(mission, settings, wind_mps=crosswind(mission, wind),
                             loop=args.loop, max_time_s=max_time)
        flights.append((f"kinematic track, crosswind {wind:g} m/s", flight))
        print(summary_line(name, mission, flight, wind, settings))
    plot_flights(mission, flights, out,
                 f"{name}: {len(mission.waypoints)} waypoints, "
                 f"{mission.path_length_m / 1000:.2f} km")
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
