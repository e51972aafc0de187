"""A stopped campaign stops whole (campaigns.stopping): SIGTERM, SIGINT or SIGKILL sent to a
running 2-worker campaign's main process leaves no process of it within 10 s, keeps the runs
already written, and a rerun into the folder completes the campaign with them as they were.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import psutil
import pytest

from campaigns.stopping import CampaignStopped, exit_code_of, stop_on_signals

REPO = Path(__file__).resolve().parents[2]
RUNS = 4


def _argv(out: Path) -> list[str]:
    return [sys.executable, "-m", "campaigns.run", "urban", "--runs", str(RUNS), "--workers",
            "2", "--seed", "5", "--max-sim-time", "400", "--no-plots", "--out", str(out)]


def _stored(out: Path) -> dict[str, bytes]:
    """The complete runs' files (a run is complete once its record is written, after its
    log)."""
    done = [p.stem for p in (out / "runs").glob("run_*.json")]
    return {p.name: p.read_bytes() for stem in sorted(done)
            for p in (out / "runs" / f"{stem}.json", out / "runs" / f"{stem}.csv")}


def _wait_for_a_stored_run_and_two_workers(main: psutil.Process, out: Path) -> list:
    deadline = time.monotonic() + 600             # the design may be computed first
    while time.monotonic() < deadline:
        assert main.is_running() and main.status() != psutil.STATUS_ZOMBIE, "ended early"
        workers = main.children(recursive=True)
        if list((out / "runs").glob("run_*.json")) and len(workers) >= 2:
            return [main, *workers]
        time.sleep(0.1)
    raise AssertionError("no run stored in time")


@pytest.mark.integration
@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT, signal.SIGKILL],
                         ids=["SIGTERM", "SIGINT", "SIGKILL"])
def test_a_stopped_campaign_leaves_no_process_and_resumes(tmp_path, sig):
    out = tmp_path / "out"
    proc = subprocess.Popen(_argv(out), cwd=REPO, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    try:
        family = _wait_for_a_stored_run_and_two_workers(psutil.Process(proc.pid), out)
        os.kill(proc.pid, sig)
        start = time.monotonic()
        _, stderr = proc.communicate(timeout=30)
        _, alive = psutil.wait_procs(family, timeout=max(0.1, 10.0 - (time.monotonic() - start)))
        assert alive == [], [p.pid for p in alive]
    finally:
        if proc.poll() is None:
            proc.kill()
    kept = _stored(out)
    assert kept and not (out / "summary.json").exists()
    assert not list((out / "runs").glob(".run_*.tmp")) or sig == signal.SIGKILL
    if sig != signal.SIGKILL:
        assert proc.returncode == 128 + sig
        name = signal.Signals(sig).name
        assert f"stopped by {name}" in stderr and "Traceback" not in stderr, stderr
    rerun = subprocess.run(_argv(out), cwd=REPO, capture_output=True, text=True, timeout=600)
    assert rerun.returncode == 0, rerun.stderr
    after = _stored(out)
    assert {name: after[name] for name in kept} == kept        # the kept runs, as they were
    summary = json.loads((out / "summary.json").read_text())
    assert summary["aggregate"]["completed"] == RUNS


def test_the_signals_raise_a_stop_naming_them_and_the_handlers_come_back():
    before = signal.getsignal(signal.SIGTERM)
    with pytest.raises(CampaignStopped) as stop:
        with stop_on_signals():
            os.kill(os.getpid(), signal.SIGTERM)
            time.sleep(1.0)
    assert stop.value.signal_name == "SIGTERM" and exit_code_of(stop.value) == 143
    assert signal.getsignal(signal.SIGTERM) is before
    assert exit_code_of(KeyboardInterrupt()) == 130
