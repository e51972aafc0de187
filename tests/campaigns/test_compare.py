"""Trajectory comparison (``python -m campaigns.compare``) on synthetic campaign folders.

The folders are written with the runner's own writers (``FlightLog.write_csv``,
``RunRecord.write``, ``write_summary``, ``CampaignSettings.to_toml``), so they have the exact
layout of ``python -m campaigns.run``: ``OUT/campaign.toml``, ``OUT/summary.json``,
``OUT/runs/run_NNN.{csv,json}``. The synthetic flight follows a planned path at 13.5 m/s with
rounded corners and a small seeded weave; oracles are closed form (a parallel offset of
``d`` is ``d`` away, a time shift of ``dt`` is ``V dt`` away by time and nothing by path).
"""

import json
import math
import shutil
import subprocess
import sys
from dataclasses import fields
from pathlib import Path

import numpy as np
import pytest

from campaigns.compare.cli import main
from campaigns.compare.comparison import compare_paths
from campaigns.compare.align import (Track, deviation_profile, path_aligned_deviation,
                                     path_progress, time_aligned_deviation)
from campaigns.compare.tolerances import DEFAULT_TOLERANCES_PATH, Tolerances, load_tolerances
from campaigns.config import SettingsError
from campaigns.sil.flight_log import COLUMNS, TIMING_COLUMNS, FlightLog, atomic_write_text, read_log
from campaigns.metrics import DEVIATION_BOUNDS, STRAIGHT_PHASE, compute_metrics
from campaigns.montecarlo import draw_runs
from campaigns.records import COMPLETED, FAILED, RunRecord, run_paths, write_summary
from campaigns.settings import CampaignSettings, load_campaign

pytestmark = pytest.mark.integration  # starts subprocesses

REPO = Path(__file__).resolve().parents[2]
SPEED_MPS = 13.5
DT_S = 0.1
RUNS = 3
#: Planned path (north, east), m: 300 m north, 250 m east, 250 m back south-west.
WAYPOINTS = [(0.0, 0.0), (300.0, 0.0), (300.0, 250.0), (50.0, 250.0)]
COL = {name: i for i, name in enumerate(COLUMNS)}


# ---------------------------------------------------------------------------- synthetic data

def _mission(folder: Path, name="synthetic.plan", waypoints=WAYPOINTS) -> Path:
    from guidance.mission_files import mission_from_local, write_plan

    mission = mission_from_local((45.0, 9.0, 0.0), [(n, e, 100.0) for n, e in waypoints],
                                 source=name)
    return write_plan(mission, folder / name)


def synthetic_log(index: int, seed: int, waypoints=WAYPOINTS) -> FlightLog:
    """A 10 Hz flight along the waypoints: corners rounded by a 40 m moving average, a
    seeded weave of up to 0.5 m across and 0.3 m in altitude, timing columns random."""
    rng = np.random.default_rng(seed)
    pts = np.array(waypoints)
    seg = np.hypot(*np.diff(pts, axis=0).T)
    arc = np.concatenate([[0.0], np.cumsum(seg)])
    fine = np.arange(0.0, arc[-1], 0.5)
    n = np.interp(fine, arc, pts[:, 0])
    e = np.interp(fine, arc, pts[:, 1])
    k = 81  # 40 m moving average: rounds the corners like a turn
    pad_n = np.concatenate([np.full(k // 2, n[0]), n, np.full(k // 2, n[-1])])
    pad_e = np.concatenate([np.full(k // 2, e[0]), e, np.full(k // 2, e[-1])])
    n = np.convolve(pad_n, np.ones(k) / k, mode="valid")
    e = np.convolve(pad_e, np.ones(k) / k, mode="valid")
    flown = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(n), np.diff(e)))])
    samples = np.arange(0.0, flown[-1], SPEED_MPS * DT_S)
    rows = samples.size
    north, east = np.interp(samples, flown, n), np.interp(samples, flown, e)
    phase_w = rng.uniform(0, 2 * np.pi, 2)
    weave = 0.5 * np.sin(samples / 40.0 + phase_w[0])
    heading = np.unwrap(np.arctan2(np.gradient(east), np.gradient(north)))
    north = north - weave * np.sin(heading)
    east = east + weave * np.cos(heading)
    data = np.zeros((rows, len(COLUMNS)))
    data[:, COL["time_s"]] = np.arange(rows) * DT_S
    data[:, COL["north_m"]], data[:, COL["east_m"]] = north, east
    data[:, COL["h_m"]] = 100.0 + 0.3 * np.sin(samples / 25.0 + phase_w[1])
    data[:, COL["airspeed_mps"]] = SPEED_MPS
    data[:, COL["psi_rad"]] = heading
    progress = samples * arc[-1] / flown[-1]
    corner = np.min(np.abs(progress[:, None] - arc[None, 1:-1]), axis=1) < 25.0
    data[:, COL["phase"]] = np.where(corner, 1, STRAIGHT_PHASE)
    data[:, COL["cte_m"]] = weave
    data[:, COL["waypoints_reached"]] = 1 + np.searchsorted(arc[1:], progress + 20.0)
    data[:, COL["mission_done"]] = 0
    data[-1, COL["mission_done"]] = 1
    data[:, COL["battery_soc_pct"]] = 100.0 - 0.011 * data[:, COL["time_s"]]
    for name, bound in DEVIATION_BOUNDS.items():  # a few samples outside the box
        data[:, COL[name]] = 0.6 * bound * np.sin(samples / (30.0 + index) + rng.uniform())
        data[rng.choice(rows, 3 + index, replace=False), COL[name]] = 1.5 * bound
    for name in TIMING_COLUMNS:
        data[:, COL[name]] = rng.uniform(1e-4, 1e-2, rows)
    return FlightLog(COLUMNS, data)


def write_campaign(out: Path, mission: Path, runs=RUNS, seed=3, wind_max_mps=1.0,
                   log_fn=synthetic_log) -> Path:
    """A campaign folder in the runner's layout, with synthetic logs."""
    settings = CampaignSettings(scenario=mission.stem, mission_path=str(mission), runs=runs,
                                seed=seed, wind_max_mps=wind_max_mps)
    (out / "runs").mkdir(parents=True)
    atomic_write_text(out / "campaign.toml", settings.to_toml())
    for spec in draw_runs(settings):
        log = log_fn(spec.index, spec.seed)
        csv_path, json_path = run_paths(out, spec.index)
        log.write_csv(csv_path)
        log = read_log(csv_path)  # metrics of the stored digits: a rewritten copy agrees
        RunRecord(spec, COMPLETED, "", 12.3, compute_metrics(log)).write(json_path)
    write_summary(out, settings)
    return out


def modified_copy(src: Path, dst: Path, index: int, change, status=COMPLETED) -> Path:
    """Copy a campaign and replace run ``index``'s log by ``change(log)`` (metrics, record
    and summary rewritten from it, as the runner would)."""
    shutil.copytree(src, dst)
    settings = load_campaign(dst / "campaign.toml")
    csv_path, json_path = run_paths(dst, index)
    log = change(read_log(csv_path))
    log.write_csv(csv_path)
    spec = draw_runs(settings)[index]
    RunRecord(spec, status, "" if status == COMPLETED else "test", 9.9,
              compute_metrics(log)).write(json_path)
    write_summary(dst, settings)
    return dst


def shifted_east(offset_m):
    def change(log):
        data = log.data.copy()
        data[:, COL["east_m"]] += offset_m
        return FlightLog(log.columns, data)
    return change


def time_shifted(dt_s):
    """The same flight ``dt_s`` ahead along its path: every column at ``t + dt_s``
    (integer columns from the nearest row), the rows beyond the end dropped."""
    def change(log):
        t = log["time_s"]
        keep = t + dt_s <= t[-1]
        data = np.empty((int(keep.sum()), len(log.columns)))
        for j, name in enumerate(log.columns):
            if name == "time_s":
                data[:, j] = t[keep]
            elif name in ("phase", "waypoints_reached", "mission_done", "active_waypoint",
                          "leg_index"):
                data[:, j] = log[name][np.searchsorted(t, t[keep] + dt_s - 1e-9)]
            else:
                data[:, j] = np.interp(t[keep] + dt_s, t, log[name])
        data[-1, COL["mission_done"]] = 1
        return FlightLog(log.columns, data)
    return change


@pytest.fixture(scope="module")
def campaign(tmp_path_factory):
    folder = tmp_path_factory.mktemp("ref")
    mission = _mission(folder)
    return write_campaign(folder / "campaign", mission)


def run_cli(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def metric(comparison, index, name):
    pair = next(p for p in comparison.pairs if p.index == index)
    return next(m for m in pair.metrics if m.name == name)


# ---------------------------------------------------------------------------- closed forms

def test_progress_along_an_l_shaped_path():
    path_n, path_e = [0.0, 100.0, 100.0], [0.0, 0.0, 50.0]
    n = np.array([0.0, 40.0, 99.0, 103.0, 102.0, 98.0, 120.0])
    e = np.array([2.0, -3.0, 1.0, 10.0, 30.0, 49.0, 70.0])
    s = path_progress(n, e, path_n, path_e)
    # on leg 0: s = north; on leg 1: s = 100 + east, clamped at the end (150)
    np.testing.assert_allclose(s, [0.0, 40.0, 99.0, 110.0, 130.0, 149.0, 150.0], atol=1e-12)


def test_parallel_offset_is_the_offset_under_both_alignments():
    t = np.arange(0.0, 30.0, 0.1)
    n = SPEED_MPS * t
    e = np.zeros_like(t)
    h = np.full_like(t, 100.0)
    s = path_progress(n, e, [0.0, 500.0], [0.0, 0.0])
    by_time = time_aligned_deviation(t, n, e, h, t, n, e + 4.0, h - 0.5)
    assert by_time.horizontal_max_m == pytest.approx(4.0, abs=1e-12)
    assert by_time.horizontal_rms_m == pytest.approx(4.0, abs=1e-12)
    assert by_time.vertical_max_m == pytest.approx(0.5, abs=1e-12)
    by_path = path_aligned_deviation(Track(t, n, e, h, s), Track(t, n, e + 4.0, h - 0.5, s))
    assert by_path.horizontal_max_m == pytest.approx(4.0, abs=1e-9)
    assert by_path.vertical_max_m == pytest.approx(0.5, abs=1e-9)
    assert by_path.matched >= 2 * t.size - 4  # only the clamped end samples are left out


def test_time_shift_is_v_dt_by_time_and_nothing_by_path():
    t = np.arange(0.0, 30.0, 0.1)
    dt = 1.25
    n_ref = SPEED_MPS * t
    n_new = SPEED_MPS * (t + dt)  # the same line, 1.25 s ahead
    zeros, h = np.zeros_like(t), np.full_like(t, 100.0)
    by_time = time_aligned_deviation(t, n_ref, zeros, h, t, n_new, zeros, h)
    assert by_time.horizontal_max_m == pytest.approx(SPEED_MPS * dt, rel=1e-12)
    s_ref = path_progress(n_ref, zeros, [0.0, 1000.0], [0.0, 0.0])
    s_new = path_progress(n_new, zeros, [0.0, 1000.0], [0.0, 0.0])
    by_path = path_aligned_deviation(Track(t, n_ref, zeros, h, s_ref),
                                     Track(t, n_new, zeros, h, s_new))
    assert by_path.horizontal_max_m == pytest.approx(0.0, abs=1e-9)
    # REF's first 1.25 s lie before NEW's start, NEW's last 1.25 s after REF's end:
    # not matched, not a deviation
    assert by_path.unmatched == pytest.approx(2 * (round(dt / 0.1) + 1), abs=2)


def test_profile_is_nan_where_the_other_track_has_no_sample_in_the_window():
    s_a = np.array([0.0, 100.0, 400.0])
    s_b = np.array([90.0, 100.0, 110.0])
    z = np.zeros(3)
    horizontal, _ = deviation_profile(Track(z, s_a, z, z, s_a), Track(z, s_b, z, z, s_b), 50.0)
    assert np.isnan(horizontal[0]) and horizontal[1] == 0.0 and np.isnan(horizontal[2])


# ---------------------------------------------------------------------------- tolerances

def test_default_file_matches_the_dataclass():
    assert load_tolerances(DEFAULT_TOLERANCES_PATH) == Tolerances()


def test_tolerances_partial_file_and_errors(tmp_path):
    path = tmp_path / "tol.toml"
    path.write_text("[tolerances]\nmission_time_s = 5\nprogress_m = inf\n")
    tol = load_tolerances(path)
    assert tol.mission_time_s == 5.0 and math.isinf(tol.progress_m)
    assert tol.cte_rms_m == Tolerances().cte_rms_m
    for text, word in [("[tolerances]\nfoo_m = 1\n", "foo_m"),
                       ("[tolerances]\ncte_rms_m = -1\n", "cte_rms_m"),
                       ("[tolerances]\ncte_rms_m = 'a'\n", "cte_rms_m"),
                       ("[other]\ncte_rms_m = 1\n", "[tolerances]"),
                       ("[tolerances\n", "TOML")]:
        path.write_text(text)
        with pytest.raises(SettingsError, match=word.replace("[", r"\[")):
            load_tolerances(path)


# ---------------------------------------------------------------------------- comparisons

@pytest.mark.slow
def test_campaign_against_itself_passes_with_zero_deviation(campaign, capsys):
    code, out, err = run_cli(capsys, campaign, campaign)
    assert code == 0, out
    assert "PASS: 3 of 3 run pairs within tolerance" in out
    assert "FAIL" not in out
    comparison = compare_paths(campaign, campaign)
    assert len(comparison.pairs) == RUNS
    for pair in comparison.pairs:
        for m in pair.metrics:
            if m.tolerance is not None:
                assert m.difference == 0.0, (pair.index, m)
        assert pair.path_deviation.matched > 0 and pair.time_deviation.matched > 0


def test_timing_columns_and_wall_times_are_not_compared(campaign, tmp_path):
    def rerandomize(log):
        data = log.data.copy()
        rng = np.random.default_rng(99)
        for name in TIMING_COLUMNS:
            data[:, COL[name]] = rng.uniform(0.5, 2.0, len(log))
        return FlightLog(log.columns, data)

    other = modified_copy(campaign, tmp_path / "new", 1, rerandomize)
    record = json.loads((other / "summary.json").read_text())["runs"][1]
    assert record["wall_time_s"] == 9.9 and record["qp_median_ms"] > 100  # timings differ
    comparison = compare_paths(campaign, other)
    assert comparison.passed
    assert all(m.difference == 0.0 for p in comparison.pairs for m in p.metrics
               if m.tolerance is not None)


@pytest.mark.slow
def test_one_shifted_run_fails_and_is_named(campaign, tmp_path, capsys):
    offset = 5.0  # > the 3 m horizontal path tolerance
    new = modified_copy(campaign, tmp_path / "new", 1, shifted_east(offset))
    code, out, err = run_cli(capsys, campaign, new)
    assert code == 1
    verdict = out.strip().splitlines()[-1]
    assert verdict.startswith("FAIL: 1 of 3 run pairs out of tolerance; run 1: ")
    assert "horizontal_path_max_m" in verdict and "run 0" not in verdict
    fail_rows = [line for line in out.splitlines() if line.rstrip().endswith("FAIL")
                 or " FAIL " in line]
    assert fail_rows and all(line.split()[0] == "1" for line in fail_rows)
    # the differing rows are printed: REF's and NEW's east differ by the offset there
    lines = out.splitlines()
    at = lines.index(next(x for x in lines if x.startswith(
        "run 1: rows at the largest deviation aligned by path")))
    header, ref_row, new_row = lines[at + 1].split(), lines[at + 2].split(), lines[at + 3].split()
    assert ref_row[0] == "REF" and new_row[0] == "NEW"
    east = header.index("east_m") + 1
    assert float(new_row[east]) - float(ref_row[east]) == pytest.approx(offset, abs=1e-6)
    assert not any(x.startswith("run 0: rows") for x in lines)
    comparison = compare_paths(campaign, new)
    # a shift east is across the north-south legs and along the east-west one
    assert metric(comparison, 1, "horizontal_time_max_m").difference == pytest.approx(
        offset, abs=1e-6)
    assert metric(comparison, 1, "horizontal_path_max_m").difference == pytest.approx(
        offset, abs=0.05)
    assert metric(comparison, 0, "horizontal_path_max_m").difference == 0.0
    assert [p.passed for p in comparison.pairs] == [True, False, True]


def test_small_shift_within_tolerance_passes(campaign, tmp_path):
    new = modified_copy(campaign, tmp_path / "new", 2, shifted_east(1.0))
    comparison = compare_paths(campaign, new)
    assert comparison.passed
    assert metric(comparison, 2, "horizontal_path_max_m").difference == pytest.approx(
        1.0, abs=0.05)


@pytest.mark.slow
def test_time_shift_on_the_same_path_passes_under_path_alignment(campaign, tmp_path,
                                                                   capsys):
    dt = 1.05
    new = modified_copy(campaign, tmp_path / "new", 0, time_shifted(dt))
    code, out, _ = run_cli(capsys, campaign, new)
    assert code == 0, out
    comparison = compare_paths(campaign, new)
    tol = Tolerances()
    by_time = metric(comparison, 0, "horizontal_time_max_m").difference
    by_path = metric(comparison, 0, "horizontal_path_max_m").difference
    # by time it is V dt away, several times the path tolerance; by path only the chord
    # error of resampling between 10 Hz samples (a few cm in the turns)
    assert by_time == pytest.approx(SPEED_MPS * dt, rel=0.02)
    assert by_time > 3 * tol.horizontal_path_max_m
    assert by_path < 0.1
    assert metric(comparison, 0, "mission_time_s").difference == pytest.approx(dt, abs=0.11)
    # judged by time with the path tolerance it would fail, and the table says why
    strict = tmp_path / "strict.toml"
    strict.write_text(f"[tolerances]\nhorizontal_time_max_m = {tol.horizontal_path_max_m}\n")
    code, out, _ = run_cli(capsys, campaign, new, "--tolerances", strict)
    assert code == 1 and "run 0: horizontal_time_max_m" in out.splitlines()[-1]


def test_failed_run_fails_the_status(campaign, tmp_path, capsys):
    new = modified_copy(campaign, tmp_path / "new", 2, lambda log: log, status=FAILED)
    code, out, _ = run_cli(capsys, campaign, new)
    assert code == 1 and "run 2: status completed -> failed" in out.splitlines()[-1]


def test_single_run_csvs(campaign, tmp_path, capsys):
    csv_ref = run_paths(campaign, 1)[0]
    code, out, _ = run_cli(capsys, csv_ref, csv_ref)
    assert code == 0 and "synthetic.plan" in out  # the campaign's mission is found
    bare = tmp_path / "bare.csv"
    shutil.copy(csv_ref, bare)
    moved = tmp_path / "moved.csv"
    shifted_east(4.0)(read_log(csv_ref)).write_csv(moved)
    code, out, _ = run_cli(capsys, bare, moved)
    assert code == 1 and "no mission file" in out
    assert "horizontal_path_max_m" in out.splitlines()[-1]


@pytest.mark.slow
def test_report_writes_markdown_and_figures(campaign, tmp_path, capsys):
    new = modified_copy(campaign, tmp_path / "new", 1, shifted_east(5.0))
    report = tmp_path / "report"
    code, out, err = run_cli(capsys, campaign, new, "--report", report)
    assert code == 1
    text = (report / "report.md").read_text()
    assert "## Run 1" in text and "**out of tolerance**" in text and "**FAIL**" in text
    assert "run 1: rows at the largest deviation aligned by path" in text
    assert "run 0: rows" not in text
    for index in range(RUNS):
        png = report / f"run_{index:03d}.png"
        assert png.is_file() and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert f"](run_{index:03d}.png)" in text
    assert not list(report.glob(".*tmp*"))


# ---------------------------------------------------------------------------- bad input

def _bad_inputs(campaign: Path, tmp: Path):
    """(name, argv, expected words in the one-line message)."""
    no_toml = tmp / "no_toml"
    shutil.copytree(campaign, no_toml)
    (no_toml / "campaign.toml").unlink()
    no_csv = tmp / "no_csv"
    shutil.copytree(campaign, no_csv)
    run_paths(no_csv, 2)[0].unlink()
    bad_csv = tmp / "bad_csv"
    shutil.copytree(campaign, bad_csv)
    run_paths(bad_csv, 0)[0].write_text("a,b\n1,2\n")
    fewer = write_campaign(tmp / "fewer", Path(load_campaign(
        campaign / "campaign.toml").mission_path), runs=2)
    other_seed = write_campaign(tmp / "seed", Path(load_campaign(
        campaign / "campaign.toml").mission_path), seed=4)
    windy = write_campaign(tmp / "windy", Path(load_campaign(
        campaign / "campaign.toml").mission_path), wind_max_mps=2.0)
    moved_wp = [(0.0, 0.0), (300.0, 0.0), (300.0, 260.0), (50.0, 250.0)]
    other_mission = _mission(tmp, "other.plan", moved_wp)
    other = write_campaign(tmp / "other_mission", other_mission)
    bad_tol = tmp / "tol.toml"
    bad_tol.write_text("[tolerances]\nhorizontal_m = 1\n")
    a_file = tmp / "a_file.txt"
    a_file.write_text("x")
    csv = run_paths(campaign, 0)[0]
    return [
        ("missing folder", [tmp / "nope", campaign], ["nope", "no such folder"]),
        ("missing NEW", [campaign, tmp / "nope"], ["NEW", "no such folder"]),
        ("not a campaign", [no_toml, campaign], ["campaign.toml"]),
        ("missing run log", [campaign, no_csv], ["run_002.csv", "missing"]),
        ("not a log", [bad_csv, campaign], ["run_000.csv", "not a flight log"]),
        ("fewer runs", [campaign, fewer], ["cannot pair", "run 2"]),
        ("other seed", [campaign, other_seed], ["cannot pair run 0", "seed"]),
        ("other wind", [campaign, windy], ["mismatched scenario", "wind_max_mps"]),
        ("other mission", [campaign, other], ["mismatched scenario", "waypoint 2"]),
        ("folder and csv", [campaign, csv], ["campaign", "run"]),
        ("not csv", [a_file, campaign], ["expected a campaign folder"]),
        ("bad tolerances", [campaign, campaign, "--tolerances", bad_tol], ["horizontal_m"]),
        ("missing tolerances", [campaign, campaign, "--tolerances", tmp / "none.toml"],
         ["none.toml"]),
        ("report is a file", [campaign, campaign, "--report", a_file], ["--report"]),
        ("unknown option", [campaign, campaign, "--fast"], ["--fast"]),
        ("one argument", [campaign], ["NEW"]),
    ]


@pytest.mark.slow
def test_bad_inputs_exit_2_with_one_line(campaign, tmp_path, capsys):
    cases = _bad_inputs(campaign, tmp_path)
    before = sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*"))
    for name, argv, words in cases:
        code, out, err = run_cli(capsys, *argv)
        assert code == 2, (name, out, err)
        assert out == "", name
        lines = err.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("campaigns.compare: error: "), (
            name, err)
        for word in words:
            assert word in lines[0], (name, lines[0])
    assert sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*")) == before


@pytest.mark.slow
def test_module_entry_point_no_traceback(campaign, tmp_path):
    result = subprocess.run([sys.executable, "-m", "campaigns.compare", str(campaign),
                             str(tmp_path / "missing")], capture_output=True, text=True,
                            cwd=REPO, timeout=120)
    assert result.returncode == 2
    assert result.stderr.count("\n") == 1 and "Traceback" not in result.stderr
    result = subprocess.run([sys.executable, "-m", "campaigns.compare", str(campaign),
                             str(campaign)], capture_output=True, text=True, cwd=REPO,
                            timeout=120)
    assert result.returncode == 0 and "PASS" in result.stdout


def test_tolerance_fields_are_the_table_metrics(campaign):
    comparison = compare_paths(campaign, campaign)
    names = {m.name for m in comparison.pairs[0].metrics} - {"status"}
    assert names == {f.name for f in fields(Tolerances)}


# ---------------------------------------------------------------------------- references

@pytest.mark.slow
def test_campaign_before_the_loop_kinds_compares_with_a_new_one(campaign, tmp_path, capsys):
    """REF written before the ``loop_*_kind`` columns and ``loop_steps`` (as the committed
    references are) against NEW with them, both ways, report included."""
    old, new = tmp_path / "old", tmp_path / "new"
    shutil.copytree(campaign, old)
    shutil.copytree(campaign, new)
    for csv_path in (old / "runs").glob("run_*.csv"):
        log = read_log(csv_path)
        keep = [j for j, c in enumerate(log.columns) if c not in ("loop_long_kind",
                                                                   "loop_lat_kind")]
        FlightLog(tuple(log.columns[j] for j in keep), log.data[:, keep]).write_csv(csv_path)
        assert "loop_lat_kind" not in read_log(csv_path).columns
    summary = json.loads((old / "summary.json").read_text())
    for run in summary["runs"]:
        run.pop("loop_steps")
    for key in ("loop_steps", "loop_step_shares"):
        summary["aggregate"].pop(key)
    atomic_write_text(old / "summary.json", json.dumps(summary))
    steps = {"longitudinal": {"hard": 90, "soft": 0, "feedback": 10},
             "lateral": {"hard": 70, "soft": 30, "feedback": 0}}
    for json_path in (new / "runs").glob("run_*.json"):
        record = json.loads(json_path.read_text())
        atomic_write_text(json_path, json.dumps({**record, "loop_steps": steps}))
    write_summary(new, load_campaign(new / "campaign.toml"))
    assert json.loads((new / "summary.json").read_text())["runs"][0]["loop_steps"] == steps
    for ref, other in ((old, new), (new, old)):
        code, out, err = run_cli(capsys, ref, other, "--report", tmp_path / f"rep-{ref.name}")
        assert code == 0, err
        assert f"PASS: {RUNS} of {RUNS} run pairs within tolerance" in out
