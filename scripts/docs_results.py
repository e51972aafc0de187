#!/usr/bin/env python3
"""Write the measured tables of the documentation from named result folders.

    python scripts/docs_results.py --campaigns results/landslide results/paddy results/urban \\
        [--validate validate.json] [--guidance DIR ...] [--benchmark bench.json] [--docs docs]

After the full campaigns, the one command that writes both pages::

    for m in landslide paddy urban; do
      python -m campaigns.run $m --runs 20 --workers 2 --seed 7777 --out results/$m
    done
    python scripts/validate_smpc.py --json > results/validate.json
    taskset -c 0 python scripts/benchmark.py --json > results/bench.json
    python scripts/docs_results.py --campaigns results/landslide results/paddy results/urban \\
        --validate results/validate.json --benchmark results/bench.json

No figure on the results and speed pages is typed by hand: this script replaces the block
between :data:`BEGIN` and :data:`END` in ``docs/results.md`` (campaigns, guarantee, linear
check, guidance comparison) and, with ``--benchmark``, in ``docs/speed.md``, and leaves the
prose around the blocks as it is. Each table is preceded by its header, lines that start
with ``> ``: the command that flew the folders (rebuilt from each folder's
``campaign.toml``), their seeds, the commit (the folder's ``summary.json`` ``commit`` if it
records one, else ``git rev-parse HEAD`` when the table is written, said so) and the
command that wrote the table. The tables themselves are those of
``scripts/campaign_table.py``, ``scripts/guarantee_table.py`` and
``scripts/guidance_table.py``. Bad input exits 2 with one line.
"""

from __future__ import annotations

import json
import shlex
import subprocess
import sys
from pathlib import Path

import campaign_table
import guarantee_table
import guidance_table
from campaigns.cli import RaisingParser, UsageError, read_json

__all__ = ["BEGIN", "END", "HEADER_PREFIX", "benchmark_command", "campaign_command",
           "write_table", "results_block", "speed_block", "replace_block", "main"]

PROG = "docs_results"
ROOT = Path(__file__).resolve().parents[1]
#: The markers of the generated block in a page; only between them may a header line
#: (one that starts with :data:`HEADER_PREFIX`) carry a commit hash (``tests/test_docs.py``).
BEGIN = "<!-- docs_results: begin (written by scripts/docs_results.py; do not edit) -->"
END = "<!-- docs_results: end -->"
HEADER_PREFIX = "> "

#: campaigns.run flags of the [campaign] keys that have one.
_FLAGS = {"runs": "--runs", "controller": "--controller", "controller_dt_s": "--controller-dt",
          "guidance": "--guidance", "seed": "--seed", "uncertainty": "--uncertainty",
          "wind_max_mps": "--wind-max", "wind_to_deg": "--wind-direction",
          "turbulence_w20_mps": "--turbulence", "max_sim_time_s": "--max-sim-time",
          "sensing": "--sensing", "autopilot": "--autopilot"}


def _git(*args: str) -> str:
    try:
        return subprocess.run(["git", *args], cwd=ROOT, capture_output=True, text=True,
                              check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return ""


def generation_commit() -> str:
    """``git rev-parse HEAD`` now, with ``+ uncommitted changes`` when the tree is dirty."""
    head = _git("rev-parse", "HEAD") or "unknown (no git)"
    dirty = _git("status", "--porcelain", "--untracked-files=no")
    return head + (" + uncommitted changes" if dirty else "")


def _settings(folder: Path):
    from campaigns.settings import SettingsError, load_campaign

    path = folder / "campaign.toml"
    if not path.is_file():
        raise UsageError(f"{path}: no campaign.toml (a python -m campaigns.run --out folder?)")
    try:
        return load_campaign(path)
    except SettingsError as exc:
        raise UsageError(str(exc)) from None


def _mission_argument(settings) -> tuple[str, float]:
    """The SCENARIO argument that flies ``settings``' mission (its name, else its file,
    relative to the checkout when inside it) and the wind direction it then defaults to."""
    from campaigns.scenarios import MISSIONS, ScenarioError, resolve_scenario

    if settings.scenario in MISSIONS:
        return settings.scenario, resolve_scenario(settings.scenario).wind_to_deg
    path = Path(settings.mission_path)
    try:
        shown = str(path.resolve().relative_to(ROOT))
    except ValueError:
        shown = str(path)
    try:
        return shown, resolve_scenario(str(path)).wind_to_deg
    except ScenarioError:
        return shown, 0.0


def campaign_command(folder: Path) -> str:
    """The ``python -m campaigns.run`` command that flies the campaign of ``folder`` (its
    flags rebuilt from ``campaign.toml``; ``--config`` when a setting has no flag)."""
    from campaigns.settings import CONTROLLERS, CampaignSettings

    settings = _settings(folder)
    mission, wind_to_deg = _mission_argument(settings)
    default = CampaignSettings(scenario=settings.scenario, mission_path=settings.mission_path,
                               wind_to_deg=wind_to_deg, controller=settings.controller,
                               controller_dt_s=CONTROLLERS[settings.controller]).flat()
    default["controller"] = "smpc"
    mine = settings.flat()
    # smpc.dt_s follows controller_dt_s: never a setting of its own
    changed = [k for k in mine if k not in ("scenario", "mission_path", "smpc.dt_s")
               and mine[k] != default[k]]
    no_flag = [k for k in changed if k not in _FLAGS and k != "known_mass_scale"]
    if no_flag:
        shown = ", ".join(f"{k} = {mine[k]!r}" for k in no_flag)
        return (f"python -m campaigns.run --config {folder / 'campaign.toml'} "
                f"(settings without a flag: {shown})")
    words = ["python", "-m", "campaigns.run", mission]
    for key in changed:
        if key == "known_mass_scale":
            words.append("--known-mass-scale")
        elif key == "turbulence_w20_mps" and mine[key] == 0.0:
            words.append("--no-turbulence")
        else:
            words += [_FLAGS[key], f"{mine[key]:g}" if isinstance(mine[key], float)
                      else str(mine[key])]
    return shlex.join(words)


def _commit_of(folder: Path) -> str | None:
    try:
        summary = json.loads((folder / "summary.json").read_text())
    except (OSError, json.JSONDecodeError):
        return None
    commit = summary.get("commit") if isinstance(summary, dict) else None
    return commit if isinstance(commit, str) and commit else None


def header(flown: list[tuple[Path, str, int]], regenerate: str, commit_now: str) -> list[str]:
    """The ``> `` lines above a table: per folder the command and seed, the commit, and the
    command that wrote the table."""
    lines = []
    for folder, command, seed in flown:
        lines.append(f"{HEADER_PREFIX}flown: `{command}` (seed {seed}; folder `{folder}`)")
    recorded = {_commit_of(folder) for folder, _, _ in flown} - {None}
    if recorded:
        lines.append(f"{HEADER_PREFIX}commit: {', '.join(sorted(recorded))} "
                     "(recorded in the folders' summary.json)")
    else:
        lines.append(f"{HEADER_PREFIX}commit: {commit_now} (HEAD when the table was "
                     "written; the folders record none)")
    lines.append(f"{HEADER_PREFIX}table written by: `{regenerate}`")
    return [line + "  " for line in lines[:-1]] + lines[-1:]  # markdown line breaks


def _campaign_tables(folders: list[Path], regenerate: str, commit_now: str) -> list[str]:
    flown = [(f, campaign_command(f), _settings(f).seed) for f in folders]
    head = header(flown, regenerate, commit_now)
    rows = [campaign_table.row(folder) for folder in folders]
    guarantee = [guarantee_table.load(folder) for folder in folders]
    return (["### Campaigns", ""] + head + ["", campaign_table.markdown(rows), "",
            "### The chance-constraint check in flight", ""] + head
            + ["", guarantee_table.campaign_tables(guarantee), ""])


def _linear_table(path: Path, regenerate: str, commit_now: str) -> list[str]:
    result = guarantee_table.load_linear_check(path)
    given = result.get("settings") or {}
    words = ["python", "scripts/validate_smpc.py"]
    for key, flag in (("runs", "--runs"), ("steps", "--steps"), ("seed", "--seed"),
                      ("start_fraction", "--start-fraction"), ("confidence", "--confidence")):
        if key in given:
            words += [flag, f"{given[key]:g}" if isinstance(given[key], float)
                      else str(given[key])]
    lines = ["### The chance-constraint check on the linear models", "",
             f"{HEADER_PREFIX}flown: `{shlex.join(words + ['--json'])}` (seed "
             f"{given.get('seed', 'not recorded')}; file `{path}`)  ",
             f"{HEADER_PREFIX}commit: {commit_now} (HEAD when the table was written)  ",
             f"{HEADER_PREFIX}table written by: `{regenerate}`", "",
             guarantee_table.linear_table(result), ""]
    return lines


def _guidance_command(folder: Path) -> tuple[str, int]:
    subs = sorted(p.parent for p in folder.glob("*/campaign.toml"))
    if not subs:
        raise UsageError(f"{folder}: no <law>-<wind>mps/campaign.toml (a "
                         "campaigns.experiments.compare_guidance --out folder?)")
    settings = [_settings(s) for s in subs]
    first = settings[0]
    laws = list(dict.fromkeys(s.guidance for s in settings))
    winds = list(dict.fromkeys(f"{s.wind_max_mps:g}" for s in settings))
    words = ["python", "-m", "campaigns.experiments.compare_guidance",
             _mission_argument(first)[0], "--runs", str(first.runs), "--seed", str(first.seed),
             "--wind", *winds, "--laws", *laws]
    if first.uncertainty != 0.3:
        words += ["--uncertainty", f"{first.uncertainty:g}"]
    if first.turbulence_w20_mps != 1.0:
        words += ["--turbulence", f"{first.turbulence_w20_mps:g}"]
    words += ["--out", str(folder)]
    return shlex.join(words), first.seed


def _guidance_tables(folders: list[Path], regenerate: str, commit_now: str) -> list[str]:
    flown = [(f, *_guidance_command(f)) for f in folders]
    missions = [guidance_table.load(folder) for folder in folders]
    return (["### Guidance laws side by side", ""] + header(flown, regenerate, commit_now)
            + ["", guidance_table.tables(missions).rstrip("\n"), ""])


def results_block(campaigns: list[Path], validate: Path | None, guidance: list[Path],
                  regenerate: str, commit_now: str) -> str:
    """The generated block of ``docs/results.md`` (markers included)."""
    lines = [BEGIN, ""]
    if campaigns:
        lines += _campaign_tables(campaigns, regenerate, commit_now)
    if validate is not None:
        lines += _linear_table(validate, regenerate, commit_now)
    if guidance:
        lines += _guidance_tables(guidance, regenerate, commit_now)
    return "\n".join(lines + [END])


#: The benchmark figures tabled on the speed page: (section, key path, what it is).
SPEED_FIGURES: tuple[tuple[str, str, str], ...] = (
    ("plant", "plant_over_bare", "the plant (battery, limits) over bare JSBSim stepping, x"),
    ("plant", "plant_with_state_reads_over_bare",
     "the same with the SIL loop's 10 Hz state reads, x"),
    ("plant", "bare_jsbsim_steps_per_s", "bare JSBSim steps per second"),
    ("sil", "real_time_factor", "real-time factor of the measured flight (nominal aircraft), x"),
    ("sil", "autopilot_share_of_wall", "autopilot share of the flight's wall time"),
    ("sil", "autopilot_step_median_ms", "autopilot step as flown, median, ms"),
    ("sil", "autopilot_step_p99_ms", "autopilot step as flown, p99, ms"),
    ("sil", "autopilot_step_max_ms", "autopilot step as flown, max, ms"),
    ("sil", "loop_without_autopilot_over_bare",
     "the loop without the autopilot (first tick to last) over bare JSBSim, x"),
    ("sil", "flight_without_autopilot_over_bare",
     "the same with the flight's setup counted in, x"),
    ("sil", "flight_setup_s", "the flight's setup (plant load and trim, guidance, autopilot), s"),
    ("sil", "jsbsim_in_flight_over_bare", "JSBSim's own step inside the flight over bare, x"),
    ("sil", "loop_with_guidance_replayed_over_bare",
     "the loop with the guidance replayed from a recorded flight over bare, x"),
    ("sil", "guidance_share_of_loop_without_autopilot",
     "the guidance's share of the loop without the autopilot"),
    ("sil", "guidance_replay_same_flight", "the replay flew the same flight bit for bit"),
    ("sil", "scaling.speedup_2_workers",
     "a campaign on 2 workers against 1 (median of the pairs), x"),
)


def _leaf(tree: dict, path: str):
    node = tree
    for part in path.split("."):
        if not isinstance(node, dict) or part not in node:
            return None
        node = node[part]
    return node


def _fmt(value) -> str:
    if isinstance(value, bool) or not isinstance(value, int | float):
        return str(value)
    return f"{value:.4g}"


#: Leaves of the smpc section's ``online`` tree that are tabled, and what they are.
_ONLINE_LEAVES = {"median_ms": "median, ms", "p99_ms": "p99, ms", "max_ms": "max, ms",
                  "unconstrained_optimal_share": "share served by the unconstrained optimum"}


def _smpc_rows(smpc: dict) -> list[tuple[str, str, str]]:
    """The smpc section's figures: (key, what, value). Under ``online``, per loop and
    backend (``piqp``, ``daqp``: as the autopilot solves the QPs; ``*_solver_only``: every
    QP through the solver) the times and the unconstrained share, and the piqp / DAQP
    ratios; under ``closed_loop``, the design's own linear models' infeasible steps."""
    rows = []

    def walk(node: dict, path: str) -> None:
        for key, value in node.items():
            name = f"{path}.{key}"
            if isinstance(value, dict):
                walk(value, name)
            elif key in _ONLINE_LEAVES and isinstance(value, int | float):
                rows.append((name, f"online QP or step, {_ONLINE_LEAVES[key]}", _fmt(value)))
            elif key.startswith("ratio_") and isinstance(value, int | float):
                rows.append((name, "piqp over DAQP, x", _fmt(value)))

    walk(smpc.get("online") or {}, "smpc.online")
    for loop, premises in (smpc.get("closed_loop") or {}).items():
        for premise, entry in (premises or {}).items():
            if isinstance(entry, dict) and "infeasible_steps" in entry:
                rows.append((f"smpc.closed_loop.{loop}.{premise}.infeasible_steps",
                             f"hard QP infeasible on the linear models, of {entry.get('steps')}"
                             " steps (paper's step, no governor)",
                             _fmt(entry["infeasible_steps"])))
    return rows


def benchmark_command(bench: dict) -> str:
    """The ``scripts/benchmark.py`` command whose JSON ``bench`` is, as far as the JSON tells
    (sections, plant steps, the flight's cap, the scaling campaign)."""
    words = ["python", "scripts/benchmark.py"]
    sections = [name for name in ("plant", "smpc", "sil") if name in bench]
    if len(sections) < 3:
        for name in sections:
            words += ["--only", name]
    steps = (bench.get("plant") or {}).get("steps")
    if isinstance(steps, int) and steps != 20000:
        words += ["--steps", str(steps)]
    sil = bench.get("sil") or {}
    if sil and not sil.get("mission_completed", True):
        words += ["--sil-sim-time", f"{sil.get('sim_time_s', 0):.0f}"]
    scaling = sil.get("scaling")
    if sil and not isinstance(scaling, dict):
        words += ["--scaling-runs", "0"]
    elif isinstance(scaling, dict) and "skipped" in scaling:  # one core: under taskset
        words = ["taskset", "-c", "0", *words]
    elif isinstance(scaling, dict) and "runs" in scaling:
        repeats = len(scaling.get("speedup_2_workers_each_pair") or []) or 3
        words += ["--scaling-runs", str(scaling["runs"]), "--scaling-sim-time",
                  f"{scaling.get('sim_time_s_per_run', 60):g}", "--scaling-repeats",
                  str(repeats)]
    return shlex.join(words + ["--json"])


def speed_block(path: Path, regenerate: str, commit_now: str) -> str:
    """The generated block of ``docs/speed.md`` from ``scripts/benchmark.py --json``."""
    bench = read_json(path)
    if not isinstance(bench, dict) or "machine" not in bench:
        raise UsageError(f"{path}: not the JSON of scripts/benchmark.py --json")
    sil = bench.get("sil") or {}
    what = (f"{sil.get('scenario', 'urban')}, {sil.get('sim_time_s', 0):.0f} s simulated"
            if sil else "no sil section")
    lines = [BEGIN, "", "### Benchmark figures", "",
             f"{HEADER_PREFIX}measured: `{benchmark_command(bench)}` (seed 0: run 0's "
             f"turbulence draw; flight: {what}; file `{path}`; "
             f"{bench['machine'].get('cpu_count')} cores, Python "
             f"{bench['machine'].get('python')})  ",
             f"{HEADER_PREFIX}commit: {commit_now} (HEAD when the table was written)  ",
             f"{HEADER_PREFIX}table written by: `{regenerate}`", "",
             "| figure | what | value |", "|---|---|---|"]
    for section, key, text in SPEED_FIGURES:
        value = _leaf(bench.get(section) or {}, key)
        lines.append(f"| `{section}.{key}` | {text} | "
                     f"{'not measured' if value is None else _fmt(value)} |")
    for key, stat, value in _smpc_rows(bench.get("smpc") or {}):
        lines.append(f"| `{key}` | {stat} | {value} |")
    return "\n".join(lines + ["", END])


def write_table(page: Path, flown: list[tuple[str, str]], regenerate: str,
                body: list[str]) -> None:
    """Replace ``page``'s block with a table under its header: one ``> LABEL: `command```
    line per flown folder, the commit and the command that wrote it, then ``body`` (the
    scripts of other pages' tables, ``chip_table.py`` and ``sensing_table.py``, use it)."""
    lines = [BEGIN, ""]
    lines += [f"{HEADER_PREFIX}{label}: `{command}`  " for label, command in flown]
    lines += [f"{HEADER_PREFIX}commit: {generation_commit()} (HEAD when the table was "
              f"written: `{regenerate}`)", "", *body, "", END]
    replace_block(page, "\n".join(lines))


def replace_block(page: Path, block: str) -> None:
    """Put ``block`` between the markers of ``page`` (markers must be there once each)."""
    text = page.read_text(encoding="utf-8")
    start, end = text.find(BEGIN), text.find(END)
    if start < 0 or end < start or text.count(BEGIN) != 1:
        raise UsageError(f"{page}: expected one {BEGIN!r} ... {END!r} block")
    page.write_text(text[:start] + block + text[end + len(END):], encoding="utf-8")


def main(argv: list[str] | None = None) -> int:
    p = RaisingParser(prog=PROG, description=__doc__.splitlines()[0])
    p.add_argument("--campaigns", nargs="+", type=Path, default=[],
                   help="python -m campaigns.run --out folders")
    p.add_argument("--validate", type=Path, default=None,
                   help="JSON of python scripts/validate_smpc.py --json")
    p.add_argument("--guidance", nargs="+", type=Path, default=[],
                   help="campaigns.experiments.compare_guidance --out folders")
    p.add_argument("--benchmark", type=Path, default=None,
                   help="JSON of python scripts/benchmark.py --json (writes docs/speed.md)")
    p.add_argument("--docs", type=Path, default=ROOT / "docs", help="the docs folder")
    try:
        args = p.parse_args(argv)
        if not (args.campaigns or args.validate or args.guidance or args.benchmark):
            raise UsageError("give --campaigns, --validate, --guidance or --benchmark")
        regenerate = shlex.join(["python", "scripts/docs_results.py",
                                 *(sys.argv[1:] if argv is None else argv)])
        commit_now = generation_commit()
        if args.campaigns or args.validate or args.guidance:
            block = results_block(args.campaigns, args.validate, args.guidance, regenerate,
                                  commit_now)
            replace_block(args.docs / "results.md", block)
            print(f"{PROG}: wrote {args.docs / 'results.md'}", file=sys.stderr)
        if args.benchmark is not None:
            replace_block(args.docs / "speed.md",
                          speed_block(args.benchmark, regenerate, commit_now))
            print(f"{PROG}: wrote {args.docs / 'speed.md'}", file=sys.stderr)
    except UsageError as exc:
        print(f"{PROG}: error: {' '.join(str(exc).split())}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
