"""``scripts/reference_flights.py`` (the committed flight-regression references) and
``scripts/ci_flight_regression.py``'s command line."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from campaigns.compare.comparison import compare_paths
from campaigns.montecarlo import draw_runs
from campaigns.records import COMPLETED, run_paths
from campaigns.sil.flight_log import read_log
from tests.campaigns.test_compare import campaign, run_cli  # noqa: F401 - fixture, helper

pytestmark = pytest.mark.integration  # starts subprocesses

REPO = Path(__file__).resolve().parents[2]


@pytest.mark.slow
def test_committed_references_are_small_complete_and_pass_against_themselves(capsys):
    from reference_flights import (REFERENCE_COLUMNS, REFERENCE_DIR,
                                   REFERENCE_RUNS, REFERENCE_SEED,
                                   SHORT_MISSIONS, reference_folders,
                                   settings_for_checkout)

    refs = reference_folders(REFERENCE_DIR)
    assert [r.name for r in refs] == sorted(s.reference_name for s in SHORT_MISSIONS)
    size = sum(p.stat().st_size for p in REFERENCE_DIR.rglob("*") if p.is_file())
    assert size < 1_000_000, f"references are {size} bytes"
    for ref in refs:
        settings = settings_for_checkout(ref)
        assert Path(settings.mission_path).is_file()
        assert settings.runs == REFERENCE_RUNS and settings.seed == REFERENCE_SEED
        summary = json.loads((ref / "summary.json").read_text())
        assert [r["seed"] for r in summary["runs"]] == [s.seed for s in draw_runs(settings)]
        assert all(r["status"] == COMPLETED for r in summary["runs"]), ref.name
        for index in range(settings.runs):
            log = read_log(run_paths(ref, index)[0])
            assert log.columns == REFERENCE_COLUMNS and len(log) > 100
            assert log["time_s"][-1] == pytest.approx(summary["runs"][index]["sim_time_s"])
        code, out, err = run_cli(capsys, ref, ref)
        assert code == 0, (ref.name, err)
        assert f"planned path: {REFERENCE_DIR / 'missions'}" in out  # found in this checkout


@pytest.mark.slow
def test_ci_script_bad_input_exits_2(tmp_path):
    script = REPO / "scripts" / "ci_flight_regression.py"
    for argv, word in [(["--references", str(tmp_path)], "no reference campaigns"),
                       (["--only", "nowhere"], "nowhere"),
                       (["--workers", "0"], "--workers")]:
        result = subprocess.run([sys.executable, str(script), *argv], capture_output=True,
                                text=True, cwd=REPO, timeout=120)
        assert result.returncode == 2, result
        assert result.stderr.count("\n") == 1 and word in result.stderr, result.stderr


def test_short_missions_keep_directions_and_cap_legs(tmp_path):
    from guidance.mission_files import load_mission

    from reference_flights import MAX_LEG_M, SHORT_MISSIONS, write_short_mission
    from campaigns.scenarios import MISSIONS

    for short in SHORT_MISSIONS:
        full = load_mission(MISSIONS[short.name]).waypoints[:short.waypoints]
        cut = load_mission(write_short_mission(short, tmp_path)).waypoints
        assert len(cut) == short.waypoints
        assert (cut[0].north_m, cut[0].east_m) == pytest.approx(
            (full[0].north_m, full[0].east_m), abs=0.01)
        for (a, b), (c, d) in zip(zip(full[:-1], full[1:]), zip(cut[:-1], cut[1:])):
            u = np.array([b.north_m - a.north_m, b.east_m - a.east_m])
            v = np.array([d.north_m - c.north_m, d.east_m - c.east_m])
            assert np.linalg.norm(v) == pytest.approx(min(np.linalg.norm(u), MAX_LEG_M),
                                                      abs=0.01)
            cross = u[0] * v[1] - u[1] * v[0]  # same direction: parallel and not reversed
            assert cross / np.linalg.norm(u) / np.linalg.norm(v) == pytest.approx(0.0, abs=1e-6)
            assert float(u @ v) > 0


def test_stored_reference_has_cut_csvs_and_compares_with_the_full_campaign(campaign,
                                                                             tmp_path):
    from reference_flights import REFERENCE_COLUMNS, store_reference

    ref = store_reference(campaign, tmp_path / "ref")
    assert not list(tmp_path.glob(".ref*"))
    log = read_log(run_paths(ref, 0)[0])
    assert log.columns == REFERENCE_COLUMNS
    full = read_log(run_paths(campaign, 0)[0])
    np.testing.assert_array_equal(log["north_m"], full["north_m"])
    size_full = sum(p.stat().st_size for p in (campaign / "runs").glob("*.csv"))
    size_cut = sum(p.stat().st_size for p in (ref / "runs").glob("*.csv"))
    assert size_cut < 0.25 * size_full
    comparison = compare_paths(ref, campaign)
    assert comparison.passed
    assert all(m.difference == 0.0 for p in comparison.pairs for m in p.metrics
               if m.tolerance is not None)
    # storing again replaces the reference atomically
    store_reference(campaign, tmp_path / "ref")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["ref"]
