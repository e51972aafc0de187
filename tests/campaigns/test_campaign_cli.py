"""End to end through the CLI on short campaigns: a 3-waypoint mission written to tmp_path.

Checks the output layout, the summary against the run files, bit-for-bit reproducibility
serial vs parallel and on Dask, a forced failing run, and resume after a kill. Each run
flies about 45 s of simulated time.
"""

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from campaigns.sil.flight_log import COLUMNS, TIMING_COLUMNS, read_log
from campaigns.sil.loop_steps import KIND_CODES, KINDS, LOOPS
from campaigns.metrics import DEVIATION_BOUNDS
from campaigns.montecarlo import draw_runs
from campaigns.run import main
from campaigns.settings import load_campaign

pytestmark = [pytest.mark.integration, pytest.mark.slow]  # subprocesses; slow


REPO = Path(__file__).resolve().parents[2]
RUNS = 3

#: summary fields that are wall-clock measurements (differ between two runs of one seed)
TIMING_KEYS = {"wall_time_s", "real_time_factor", "wall_per_sim", "compute_per_sim_s",
               "qp_median_ms", "qp_p99_ms", "compute_s", "step_median_ms", "step_p99_ms"}


@pytest.fixture(scope="module")
def short_mission(tmp_path_factory):
    """Three waypoints: 250 m north, turn right, 200 m east, at 100 m above home."""
    from guidance.mission_files import mission_from_local, write_plan

    folder = tmp_path_factory.mktemp("mission")
    mission = mission_from_local((45.0, 9.0, 0.0),
                                 [(0.0, 0.0, 100.0), (250.0, 0.0, 100.0), (250.0, 200.0, 100.0)],
                                 source="short")
    return write_plan(mission, folder / "short.plan")


def _argv(plan, out, *extra):
    return [str(plan), "--runs", str(RUNS), "--seed", "5", "--out", str(out), *extra]


@pytest.fixture(scope="module")
def pool_campaign(short_mission, tmp_path_factory):
    out = tmp_path_factory.mktemp("pool") / "campaign"
    code = main(_argv(short_mission, out, "--workers", "2"))
    return code, out


def _strip_timing(value):
    if isinstance(value, dict):
        return {k: _strip_timing(v) for k, v in value.items() if k not in TIMING_KEYS}
    if isinstance(value, list):
        return [_strip_timing(v) for v in value]
    return value


def _logs_equal_but_timing(a: Path, b: Path) -> None:
    la, lb = read_log(a), read_log(b)
    assert la.columns == lb.columns and la.columns[:len(COLUMNS)] == COLUMNS
    keep = [i for i, c in enumerate(la.columns) if c not in TIMING_COLUMNS]
    assert la.data.shape == lb.data.shape
    same = np.array_equal(la.data[:, keep], lb.data[:, keep], equal_nan=True)
    if not same:
        rows, cols = np.nonzero(~np.isclose(la.data[:, keep], lb.data[:, keep], rtol=0,
                                            atol=0, equal_nan=True))
        first = [(int(r), la.columns[keep[c]]) for r, c in zip(rows[:5], cols[:5])]
        pytest.fail(f"{a.name} differs from {b.name} at (row, column) {first}")


def check_loop_steps(run: dict, log, steps_per_row: int) -> None:
    """``run["loop_steps"]`` has the shape of :mod:`campaigns.sil.loop_steps`, counts every
    autopilot step of each loop once (the log's ``qp_solves`` summed) and its fallbacks are
    the log's; with one step per row (SMPC at 0.1 s) it also counts the log's kind columns."""
    steps = run["loop_steps"]
    assert set(steps) == set(LOOPS)
    assert all(set(steps[loop]) == set(KINDS) for loop in LOOPS)
    solves = int(np.sum(log["qp_solves"]))
    assert solves == 1 + steps_per_row * (len(log) - 1)  # a step at t = 0, then per row
    for loop in LOOPS:
        assert sum(steps[loop].values()) == solves, loop
    assert run["fallbacks"] == np.sum(log["fallbacks"])
    assert sum(steps[loop]["soft"] + steps[loop]["feedback"] for loop in LOOPS) == (
        run["fallbacks"])
    for loop, column in (("longitudinal", "loop_long_kind"), ("lateral", "loop_lat_kind")):
        assert set(np.unique(log[column])) <= set(KIND_CODES.values())
        if steps_per_row == 1:
            for kind, code in KIND_CODES.items():
                assert np.sum(log[column] == code) == steps[loop][kind], (loop, kind)


def test_layout_summary_and_metrics(pool_campaign, short_mission):
    code, out = pool_campaign
    assert code == 0
    names = sorted(p.name for p in (out / "runs").iterdir())
    assert names == [f"run_{i:03d}.{ext}" for i in range(RUNS) for ext in ("csv", "json")]
    settings = load_campaign(out / "campaign.toml")
    assert settings.runs == RUNS and settings.seed == 5
    assert settings.mission_path == str(Path(short_mission).resolve())
    summary = json.loads((out / "summary.json").read_text())
    assert summary["scenario"] == "short" and summary["controller"] == "smpc"
    specs = draw_runs(settings)
    for spec, run in zip(specs, summary["runs"]):
        assert run["status"] == "completed", run.get("reason")
        assert run["mission_completed"] and run["waypoints_reached"] == 3
        for key in ("index", "seed", "mass_scale", "speed_scale", "inertia_scale", "wind_mps"):
            assert run[key] == getattr(spec, key)
        assert set(run["violation_fraction"]) == set(DEVIATION_BOUNDS)
        assert 0.0 <= run["battery_used_pct"] < 5.0
        assert run["cte_rms_m"] <= run["cte_max_m"] < 50.0
        assert run["qp_median_ms"] <= run["qp_p99_ms"]
        log = read_log(out / "runs" / f"run_{spec.index:03d}.csv")
        # 10 Hz log from t = 0, about 450 m of path at the run's airspeed
        np.testing.assert_allclose(np.diff(log["time_s"]), 0.1, atol=1e-6)
        assert log["time_s"][0] == 0.0
        assert 20.0 < run["sim_time_s"] < 120.0
        # summary metrics are those of the run file
        assert run["sim_time_s"] == pytest.approx(log["time_s"][-1], abs=1e-6)
        assert run["battery_used_pct"] == pytest.approx(
            log["battery_soc_pct"][0] - log["battery_soc_pct"][-1], abs=1e-6)
        assert abs(log["h_m"] - 100.0).max() < 10.0
        check_loop_steps(run, log, steps_per_row=1)
    agg = summary["aggregate"]
    assert (agg["runs"], agg["completed"], agg["failed"]) == (RUNS, RUNS, 0)
    for loop in LOOPS:
        for kind in KINDS:
            assert agg["loop_steps"][loop][kind] == sum(r["loop_steps"][loop][kind]
                                                        for r in summary["runs"])
        total = sum(agg["loop_steps"][loop].values())
        assert agg["loop_step_shares"][loop] == pytest.approx(
            {k: agg["loop_steps"][loop][k] / total for k in KINDS}, rel=1e-12)
    for name in ("tracks.png", "states.png", "battery_compute.png", "guarantee.png"):
        assert (out / "figures" / name).stat().st_size > 10_000
    # the chance-constraint check beside the summary, on the same samples
    guarantee = json.loads((out / "guarantee.json").read_text())
    assert guarantee["runs"] == RUNS and set(guarantee["states"]) == set(DEVIATION_BOUNDS)
    for name, entry in guarantee["states"].items():
        assert entry["violation_share"] == pytest.approx(agg["violation_fraction"][name])
        assert entry["worst_run_share"] == pytest.approx(agg["violation_fraction_max"][name])
        assert entry["upper_bound"] > entry["violation_share"]


def test_serial_run_reproduces_parallel_bit_for_bit(pool_campaign, short_mission, tmp_path):
    _, pool_out = pool_campaign
    out = tmp_path / "serial"
    # rerun from the campaign.toml the pool campaign wrote: it holds every setting
    assert main(["--config", str(pool_out / "campaign.toml"), "--out", str(out),
                 "--workers", "1", "--no-plots"]) == 0
    assert (out / "campaign.toml").read_text() == (pool_out / "campaign.toml").read_text()
    for i in range(RUNS):
        _logs_equal_but_timing(pool_out / "runs" / f"run_{i:03d}.csv",
                               out / "runs" / f"run_{i:03d}.csv")
    a = json.loads((pool_out / "summary.json").read_text())
    b = json.loads((out / "summary.json").read_text())
    assert _strip_timing(a) == _strip_timing(b)
    assert not (out / "figures").exists()


def test_dask_local_cluster_gives_the_pool_summary(pool_campaign, short_mission, tmp_path):
    distributed = pytest.importorskip("distributed")
    _, pool_out = pool_campaign
    out = tmp_path / "dask"
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        code = main(_argv(short_mission, out, "--dask", cluster.scheduler_address,
                          "--no-plots"))
    assert code == 0
    a = json.loads((pool_out / "summary.json").read_text())
    b = json.loads((out / "summary.json").read_text())
    assert _strip_timing(a) == _strip_timing(b)
    for i in range(RUNS):
        _logs_equal_but_timing(pool_out / "runs" / f"run_{i:03d}.csv",
                               out / "runs" / f"run_{i:03d}.csv")


def test_failing_run_is_recorded_and_others_complete(short_mission, tmp_path):
    """Run 1 is flown by a double whose plant departs (tests/campaigns/doubles.py): its
    failure is recorded with its reason and what was flown, the other runs complete."""
    from campaigns.runner import run_campaign
    from tests.campaigns.doubles import DivergeRun

    from campaigns.settings import CampaignSettings

    out = tmp_path / "fail"
    settings = CampaignSettings(scenario="short", mission_path=str(short_mission), runs=RUNS,
                                seed=5)
    out.mkdir()
    (out / "campaign.toml").write_text(settings.to_toml())
    result = run_campaign(settings, out, workers=1, autopilot_for=DivergeRun(1))
    assert result.flown == RUNS
    summary = json.loads((out / "summary.json").read_text())
    assert summary == result.summary
    status = [r["status"] for r in summary["runs"]]
    assert status == ["completed", "failed", "completed"]
    reason = summary["runs"][1]["reason"]
    assert reason.startswith("PlantDivergence") and "diverged" in reason
    assert summary["aggregate"]["failed"] == 1 and summary["aggregate"]["completed"] == 2
    # the failed run's log holds what was flown before the divergence
    log = read_log(out / "runs" / "run_001.csv")
    assert 0 < len(log) and log["time_s"][-1] < 60.0
    # ... and its loop steps: the double's inner autopilot served one per 0.1 s row
    steps = summary["runs"][1]["loop_steps"]
    for loop in LOOPS:
        assert len(log) <= sum(steps[loop].values()) <= len(log) + 1
    assert np.all(log["throttle_cmd"][1:] == 0.0) and np.all(log["elevator_cmd"][1:] == 0.2)


def test_resume_after_kill(short_mission, tmp_path):
    """A campaign ended as a kill ends it (the runner's fault hook, right after its first run
    is stored) resumes where it stopped: the stored run is not flown again, a half-written
    file the kill left is removed, every run completes."""
    from campaigns.runner import KILL_AFTER_RUNS_ENV, KILLED_EXIT

    out = tmp_path / "killed"
    cmd = [sys.executable, "-m", "campaigns.run", *_argv(short_mission, out, "--workers", "1",
                                                          "--no-plots")]
    env = dict(os.environ, PYTHONPATH=str(REPO))
    env.pop(KILL_AFTER_RUNS_ENV, None)
    killed = subprocess.run(cmd, cwd=REPO, env={**env, KILL_AFTER_RUNS_ENV: "1"},
                            capture_output=True, text=True, timeout=600)
    assert killed.returncode == KILLED_EXIT, killed.stderr[-2000:]
    first = out / "runs" / "run_000.json"
    assert first.exists(), killed.stderr[-2000:]
    done_before = {p.name for p in (out / "runs").glob("run_*.json")}
    assert done_before == {"run_000.json"} and len(done_before) < RUNS
    assert not (out / "summary.json").exists()  # ended before the summary, as a kill
    half = out / "runs" / ".run_001.csv.99999.tmp"  # what a kill inside a write leaves
    half.write_text("time_s,north_m\n0.0,")
    stamp = first.stat().st_mtime_ns
    resumed = subprocess.run(cmd, cwd=REPO, env=env, capture_output=True, text=True,
                             timeout=600)
    assert resumed.returncode == 0, resumed.stderr[-2000:]
    assert f"resume: {len(done_before)} of {RUNS} runs already complete" in resumed.stderr
    assert first.stat().st_mtime_ns == stamp  # not flown again
    assert not list((out / "runs").glob(".*.tmp"))  # a half-written file of the kill is gone
    summary = json.loads((out / "summary.json").read_text())
    assert [r["status"] for r in summary["runs"]] == ["completed"] * RUNS


def test_resume_with_other_settings_is_refused(pool_campaign, short_mission, capsys):
    _, out = pool_campaign
    before = (out / "summary.json").read_text()
    assert main([str(short_mission), "--runs", "3", "--seed", "6", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "seed = 5" in err and err.count("\n") == 1
    assert (out / "summary.json").read_text() == before


def test_mavlink_streams_every_run_as_its_own_system(pool_campaign, short_mission, tmp_path):
    """``--mavlink`` streams each run as system ``index + 1`` to a ground station (a pymavlink
    peer on loopback), and the flights are the pool campaign's, bit for bit (its first
    8 s: the same runs, only cut short)."""
    import socket

    os.environ.setdefault("MAVLINK20", "1")
    from pymavlink import mavutil

    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    gcs = mavutil.mavlink_connection(f"udpin:127.0.0.1:{port}")
    out = tmp_path / "mav"
    cmd = [sys.executable, "-m", "campaigns.run", str(short_mission), "--runs", str(RUNS),
           "--seed", "5", "--workers", "1", "--no-plots", "--max-sim-time", "8", "--out",
           str(out), "--mavlink", f"udpout:127.0.0.1:{port}", "--speedup", "20"]
    env = dict(os.environ, PYTHONPATH=str(REPO), MAVLINK20="1")
    proc = subprocess.Popen(cmd, cwd=REPO, env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE)
    positions: dict[int, list] = {}
    modes = set()
    asked, answers = False, []
    try:
        deadline = time.monotonic() + 180
        while time.monotonic() < deadline:
            msg = gcs.recv_match(blocking=True, timeout=0.5)
            if msg is None:
                if proc.poll() is not None:
                    break
                continue
            if msg.get_type() == "GLOBAL_POSITION_INT":
                positions.setdefault(msg.get_srcSystem(), []).append(
                    (msg.lat * 1e-7, msg.lon * 1e-7, msg.relative_alt * 1e-3))
            elif msg.get_type() == "HEARTBEAT" and msg.system_status == 4:  # ACTIVE
                modes.add((msg.get_srcSystem(), mavutil.mode_string_v10(msg)))
            elif msg.get_type() in ("COMMAND_ACK", "PARAM_VALUE"):
                answers.append((msg.get_srcSystem(), msg))
            if (msg.get_type() == "ATTITUDE" and msg.time_boot_ms > 4000 and not asked
                    and msg.get_srcSystem() == 2):
                # a ground station that tries to change a run (RTL, WP_RADIUS) is told no
                asked = True
                gcs.mav.command_long_send(2, 1, 20, 0, 0, 0, 0, 0, 0, 0, 0)
                gcs.mav.param_set_send(2, 1, b"WP_RADIUS", 50.0, 9)
    finally:
        proc.wait(timeout=120)
        gcs.close()
    assert proc.returncode == 0, proc.stderr.read().decode()[-2000:]
    assert sorted(positions) == [1, 2, 3]
    ack = next(m for system, m in answers if system == 2 and m.get_type() == "COMMAND_ACK")
    assert ack.command == 20 and ack.result == 2  # RTL: MAV_RESULT_DENIED
    echo = next(m for system, m in answers if system == 2 and m.get_type() == "PARAM_VALUE")
    assert (echo.param_id, echo.param_value) == ("WP_RADIUS", 20.0)
    assert modes == {(1, "AUTO"), (2, "AUTO"), (3, "AUTO")}
    for system, track in positions.items():
        # 8 s simulated at 10 Hz: about 80 positions of each run
        assert 60 <= len(track) <= 90, (system, len(track))
        lat, lon, alt = track[-1]
        assert abs(lat - 45.0) < 0.01 and abs(lon - 9.0) < 0.01 and abs(alt - 100.0) < 10.0
    summary = json.loads((out / "summary.json").read_text())
    assert [r["status"] for r in summary["runs"]] == ["completed"] * RUNS
    _, pool = pool_campaign
    keep = [i for i, c in enumerate(COLUMNS) if c not in TIMING_COLUMNS]
    for index in range(RUNS):
        streamed = read_log(out / "runs" / f"run_{index:03d}.csv")
        flown = read_log(pool / "runs" / f"run_{index:03d}.csv")
        rows = len(streamed)
        assert rows == 81
        assert np.array_equal(streamed.data[:, keep], flown.data[:rows, keep], equal_nan=True), \
            f"run {index} streamed is not the run flown without telemetry"
