"""``python -m campaigns.experiments.compare_guidance`` and the ``--guidance`` plumbing: same
draws for
every law and wind level, rows recomputed from the run files, overshoot on hand-made logs,
failed runs kept with their reason, resume, bad input."""

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from campaigns.experiments.compare_guidance import main
from campaigns.sil.flight_log import FlightLog, read_log
from campaigns.experiments.guidance_comparison import (ROW_KEYS, campaign_folder, guidance_row,
                                                       turn_overshoots_m)
from campaigns.montecarlo import draw_runs
from campaigns.records import FAILED, RunRecord, run_paths
from campaigns.run import _settings_from_args, build_parser
from campaigns.settings import CampaignSettings, load_campaign

from tests.conftest import GUIDANCE_WINDS_MPS as WINDS

pytestmark = [pytest.mark.integration, pytest.mark.slow]  # subprocesses; slow

REPO = Path(__file__).resolve().parents[2]

LAWS = ("paper", "l1", "npfg")


@pytest.fixture(scope="module")
def comparison(guidance_comparison):
    return guidance_comparison


def test_rows_layout_and_files(comparison):
    code, out, _ = comparison
    assert code == 0
    rows = json.loads((out / "guidance.json").read_text())
    assert [(r["law"], r["wind_mps"]) for r in rows] == [(g, w) for w in WINDS for g in LAWS]
    for row in rows:
        assert list(row)[:len(ROW_KEYS)] == list(ROW_KEYS)
        assert row["runs"] == 2 and row["completed"] == 2 and row["failed"] == []
        assert 0.0 <= row["fallback_share"] <= 1.0
        assert row["cte_rms_m"] <= row["cte_max_m"]
    table = (out / "guidance.md").read_text()
    assert sum(line.startswith(f"| {law} |") for line in table.splitlines()
               for law in LAWS) == len(rows)
    assert (out / "tracks.png").stat().st_size > 10_000


def test_same_draws_for_every_law_and_wind_and_the_wind_fixed(comparison):
    _, out, _ = comparison
    seen = {}
    for wind in WINDS:
        for law in LAWS:
            folder = campaign_folder(out, law, wind)
            settings = load_campaign(folder / "campaign.toml")
            assert (settings.guidance, settings.wind_draw, settings.wind_max_mps) == (
                law, "fixed", wind)
            for index in range(2):
                record = json.loads(run_paths(folder, index)[1].read_text())
                assert record["wind_mps"] == wind
                draw = tuple(record[k] for k in ("seed", "mass_scale", "speed_scale",
                                                 "inertia_scale", "turbulence_seed"))
                assert seen.setdefault(index, draw) == draw
    assert seen[0] != seen[1]


def test_the_laws_fly_differently(comparison):
    """Same draw, different law: different tracks (the option reaches the SIL loop)."""
    _, out, _ = comparison
    tracks = [read_log(run_paths(campaign_folder(out, law, 6.0), 0)[0]) for law in LAWS]
    for a, b in ((0, 1), (0, 2), (1, 2)):
        n = min(len(tracks[a]), len(tracks[b]))
        assert np.max(np.abs(tracks[a]["east_m"][:n] - tracks[b]["east_m"][:n])) > 1.0


def test_rows_recomputed_from_the_run_files(comparison):
    _, out, _ = comparison
    rows = json.loads((out / "guidance.json").read_text())
    points = [(0.0, 0.0), (150.0, 0.0), (150.0, 150.0)]
    for row in rows:
        folder = campaign_folder(out, row["law"], row["wind_mps"])
        logs = [read_log(run_paths(folder, i)[0]) for i in range(2)]
        records = [json.loads(run_paths(folder, i)[1].read_text()) for i in range(2)]
        straight = np.concatenate([log["cte_m"][log["phase"] == 2] for log in logs])
        assert row["cte_rms_m"] == pytest.approx(math.sqrt(np.mean(straight ** 2)))
        assert row["cte_max_m"] == pytest.approx(np.max(np.abs(straight)))
        assert row["mission_time_s"] == pytest.approx(np.mean([r["sim_time_s"]
                                                               for r in records]))
        assert row["battery_used_pct"] == pytest.approx(np.mean([r["battery_used_pct"]
                                                                 for r in records]))
        # the mission's points about home are the corner's within the frame's rounding
        over = [max(turn_overshoots_m(log, points) or [0.0]) for log in logs]
        assert row["overshoot_m"] == pytest.approx(np.mean(over), abs=0.05)
        steps = [r["loop_steps"] for r in records]
        total = sum(sum(s[loop].values()) for s in steps for loop in s)
        other = sum(s[loop]["soft"] + s[loop]["feedback"] for s in steps for loop in s)
        assert row["fallback_share"] == pytest.approx(other / total)


def test_rerun_resumes_without_flying(comparison, capsys):
    code, out, argv = comparison
    before = (out / "guidance.json").read_text()
    assert main(argv + ["--no-plots"]) == code
    assert (out / "guidance.json").read_text() == before
    assert "resume: 2 of 2 runs already complete" in capsys.readouterr().err


def _log(legs, cte):
    return FlightLog(("leg_index", "cte_m"), np.column_stack([legs, cte]).astype(float))


def test_overshoot_past_the_line_of_each_turn():
    points = [(0.0, 0.0), (200.0, 0.0), (200.0, 200.0), (200.0, 400.0), (0.0, 400.0)]
    # leg 0 (the start), leg 1 after a right angle: from 20 m left (cte -20) to 6 m past
    # (cte +6) and back; leg 2 is straight on (not a turn) with a crossing of 3 m; leg 3
    # after a right angle, joined from its right without crossing
    legs = [0] * 5 + [1] * 6 + [2] * 4 + [3] * 4
    cte = [0.0, 0.5, -0.5, 0.2, 0.0] + [-20.0, -8.0, 2.0, 6.0, 1.0, 0.0] + [
        0.0, -3.0, 3.0, 0.0] + [15.0, 7.0, 2.0, 0.5]
    assert turn_overshoots_m(_log(legs, cte), points) == pytest.approx([6.0, 0.0])
    # the approach (leg -1) and the first block are not turns
    assert turn_overshoots_m(_log([-1, -1, 0, 0], [5.0, 1.0, -4.0, 2.0]), points) == []
    assert turn_overshoots_m(_log([], []), points) == []


def test_a_failed_run_is_a_row_entry_with_its_reason(tmp_path, corner_mission):
    settings = CampaignSettings(scenario="corner", mission_path=str(corner_mission), runs=2,
                                guidance="npfg", wind_draw="fixed", wind_max_mps=8.0)
    specs = draw_runs(settings)
    reason = "WaypointUnreachable: waypoint 1 not reached after 3.0 turns around it"
    (tmp_path / "runs").mkdir()
    RunRecord(specs[0], FAILED, reason).write(run_paths(tmp_path, 0)[1])
    row = guidance_row(tmp_path, settings)
    assert (row["completed"], row["cte_rms_m"], row["overshoot_m"]) == (0, None, None)
    assert row["failed"] == [{"run": 0, "reason": reason},
                             {"run": 1, "reason": "no run record"}]


@pytest.mark.parametrize("argv,needle", [
    (["nowhere"], "expected one of landslide, paddy, urban"),
    (["{plan}", "--runs", "0"], "--runs"),
    (["{plan}", "--wind", "-1"], "--wind"),
    (["{plan}", "--wind"], "--wind"),
    (["{plan}", "--laws", "pid"], "--laws"),
    (["{plan}", "--workers", "-1"], "--workers"),
    (["{plan}", "--uncertainty", "2"], "uncertainty"),
])
def test_bad_input_exits_2_with_one_line_and_writes_nothing(tmp_path, capsys, argv, needle,
                                                            corner_mission):
    out = tmp_path / "out"
    argv = [a.replace("{plan}", str(corner_mission)) for a in argv] + ["--out", str(out)]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1, err
    assert err.startswith("campaigns.experiments.compare_guidance: error:"), err
    assert needle in err
    assert not out.exists()


def test_run_and_config_take_the_guidance(tmp_path, corner_mission):
    args = build_parser().parse_args([str(corner_mission), "--guidance", "l1"])
    assert _settings_from_args(args).guidance == "l1"
    assert _settings_from_args(build_parser().parse_args([str(corner_mission)])).guidance == (
        "paper")
    toml = tmp_path / "campaign.toml"
    toml.write_text(CampaignSettings(scenario="c", mission_path=str(corner_mission),
                                     guidance="npfg").to_toml())
    assert _settings_from_args(build_parser().parse_args(["--config", str(toml)])).guidance == (
        "npfg")
    args = build_parser().parse_args(["--config", str(toml), "--guidance", "paper"])
    assert _settings_from_args(args).guidance == "paper"


def test_fly_rejects_an_unknown_guidance_in_one_line():
    out = subprocess.run([sys.executable, "-m", "campaigns.fly", "--mavlink",
                          "udpout:127.0.0.1:1", "--guidance", "pid"], capture_output=True,
                         text=True, env=dict(os.environ, PYTHONPATH=str(REPO)), timeout=60)
    assert out.returncode == 2
    assert len(out.stderr.strip().splitlines()) == 1 and "--guidance" in out.stderr


def test_best_by_metric_names_the_lowest_and_the_runner_up():
    from campaigns.experiments.guidance_comparison import best_by_metric

    def row(law, cte, share, time):
        return {"law": law, "wind_mps": 5.0, "cte_rms_m": cte, "cte_max_m": None,
                "overshoot_m": None, "mission_time_s": time, "battery_used_pct": None,
                "fallback_share": share}

    rows = [row("paper", 4.0, 0.0, 300.0), row("l1", 1.0, 0.0, 200.0),
            row("npfg", 2.0, 0.0, None)]
    best = {b["metric"]: b for b in best_by_metric(rows)}
    assert set(best) == {"cte_rms_m", "mission_time_s", "fallback_share"}
    cte = best["cte_rms_m"]
    assert (cte["best"], cte["value"], cte["next"], cte["next_value"]) == ("l1", 1.0, "npfg",
                                                                           2.0)
    assert (cte["margin"], cte["ratio"]) == (1.0, 2.0)
    time = best["mission_time_s"]  # npfg has no completed run: two laws compared
    assert (time["best"], time["next"], time["margin"]) == ("l1", "paper", 100.0)
    share = best["fallback_share"]  # all zero: a tie, no runner-up, no ratio
    assert share["best"] == "l1 = npfg = paper" and share["next"] is None
    assert share["margin"] is None and share["ratio"] is None
