"""``python -m campaigns.experiments.guarantee`` on a synthetic campaign folder: every count
recounted by
hand from the run CSVs (read with the csv module, not the project's reader), the bounds
against scipy's Beta quantile, the verdicts, the figure, and bad input."""

import csv
import json
import subprocess
import sys

import numpy as np
import pytest
from scipy.stats import beta

from campaigns.sil.flight_log import COLUMNS, FlightLog
from campaigns.experiments.guarantee import main
from campaigns.sil.loop_steps import KIND_CODES
from campaigns.metrics import DEVIATION_BOUNDS, compute_metrics
from campaigns.montecarlo import draw_runs
from campaigns.records import RunRecord, run_paths, write_summary
from campaigns.settings import CampaignSettings
from guidance.waypoints import Phase

pytestmark = pytest.mark.integration  # starts subprocesses

ROWS = 400
COL = {name: i for i, name in enumerate(COLUMNS)}
LONG = ("du_mps", "dalpha_rad", "dtheta_rad", "dq_radps", "dh_m")


def synthetic_log(index: int) -> FlightLog:
    """40 s; rows 100..199 a turn, the rest straight; deviations drawn from a seeded
    generator so that some states leave the box in some runs (dp_radps often, in turns;
    dh_m on a few samples of run 1 only), the lateral loop on the soft QP in rows 150..169
    and the longitudinal on the feedback in rows 300..309 of run 0."""
    rng = np.random.default_rng(100 + index)
    data = np.zeros((ROWS, len(COLUMNS)))
    data[:, COL["time_s"]] = np.arange(ROWS) * 0.1
    data[:, COL["h_m"]] = 100.0
    data[:, COL["battery_soc_pct"]] = 100.0
    data[:, COL["phase"]] = Phase.STRAIGHT
    data[100:200, COL["phase"]] = Phase.TURN
    for name, bound in DEVIATION_BOUNDS.items():
        data[:, COL[name]] = rng.uniform(-0.5, 0.5, ROWS) * bound
    # p outside in turns: 30 of 100 turn rows, in 10 separate episodes of 3 rows
    starts = rng.choice(np.arange(100, 198, 6), 10, replace=False)
    for s in starts:
        data[s:s + 3, COL["dp_radps"]] = 1.5 * DEVIATION_BOUNDS["dp_radps"]
    if index == 1:
        data[[10, 11, 250], COL["dh_m"]] = -2.5
    if index == 0:
        data[150:170, COL["loop_lat_kind"]] = KIND_CODES["soft"]
        data[300:310, COL["loop_long_kind"]] = KIND_CODES["feedback"]
        data[300:310, COL["du_mps"]] = 3.0  # u outside exactly on the feedback rows
    data[-1, COL["mission_done"]] = 1
    return FlightLog(COLUMNS, data)


@pytest.fixture
def campaign(tmp_path):
    """Four runs: 0, 1, 3 completed, 2 failed (not counted)."""
    out = tmp_path / "campaign"
    (out / "runs").mkdir(parents=True)
    settings = CampaignSettings(scenario="synthetic", mission_path=str(tmp_path / "m.plan"),
                                runs=4, seed=3)
    (out / "campaign.toml").write_text(settings.to_toml())
    for spec in draw_runs(settings):
        log = synthetic_log(spec.index)
        csv_path, json_path = run_paths(out, spec.index)
        log.write_csv(csv_path)
        status = "failed" if spec.index == 2 else "completed"
        RunRecord(spec, status, "diverged" if status == "failed" else "", 1.0,
                  compute_metrics(log)).write(json_path)
    write_summary(out, settings)
    return out


def recount(folder, runs=(0, 1, 3)):
    """By hand, from the CSV text: per state the outside flags of each counted run, the
    phases and the kind of the state's loop."""
    flags, phases, kinds = {n: [] for n in DEVIATION_BOUNDS}, [], {n: [] for n in
                                                                    DEVIATION_BOUNDS}
    for index in runs:
        with open(folder / "runs" / f"run_{index:03d}.csv", newline="") as handle:
            rows = list(csv.DictReader(handle))
        phases.append([int(r["phase"]) for r in rows])
        for name, bound in DEVIATION_BOUNDS.items():
            flags[name].append([abs(float(r[name])) > bound for r in rows])
            kind_col = "loop_long_kind" if name in LONG else "loop_lat_kind"
            kinds[name].append([int(r[kind_col]) for r in rows])
    return flags, phases, kinds


def upper(k, n, c):
    return 1.0 if k == n else float(beta.ppf(c, k + 1, n - k))


def run_json(folder, capsys, *extra):
    code = main([str(folder), "--json", "--no-figure", *extra])
    out = capsys.readouterr()
    assert code == 0, out.err
    return json.loads(out.out)


@pytest.mark.parametrize("confidence", [0.99, 0.9])
def test_every_number_agrees_with_a_recount_from_the_csvs(campaign, capsys, confidence):
    args = () if confidence == 0.99 else ("--confidence", str(confidence))
    result = run_json(campaign, capsys, *args)
    assert result["runs"] == 3 and result["failed_runs"] == [2]
    assert result["confidence"] == confidence and result["epsilon"] == 0.05
    flags, phases, kinds = recount(campaign)
    all_phases = [p for run in phases for p in run]
    assert result["samples"] == len(all_phases) == 3 * ROWS
    summary = json.loads((campaign / "summary.json").read_text())["aggregate"]
    for name in DEVIATION_BOUNDS:
        e = result["states"][name]
        pooled = [f for run in flags[name] for f in run]
        k, n = sum(pooled), len(pooled)
        assert (e["violations"], e["samples"]) == (k, n)
        assert e["violation_share"] == pytest.approx(k / n, rel=1e-12)
        assert e["violation_share"] == pytest.approx(summary["violation_fraction"][name])
        assert e["upper_bound"] == pytest.approx(upper(k, n, confidence), rel=1e-10)
        per_run = [sum(run) / len(run) for run in flags[name]]
        r = sum(any(run) for run in flags[name])
        assert e["runs_with_violation"] == r and e["runs"] == 3
        assert e["run_upper_bound"] == pytest.approx(upper(r, 3, confidence), rel=1e-10)
        assert e["worst_run_share"] == pytest.approx(max(per_run), rel=1e-12)
        assert e["worst_run"] == (0, 1, 3)[int(np.argmax(per_run))]
        assert [one["shares"][name] for one in result["per_run"]] == pytest.approx(per_run)
        for phase in Phase:
            sel = [f for f, p in zip(pooled, all_phases) if p == phase]
            got = e["by_phase"][phase.label]
            assert (got["violations"], got["samples"]) == (sum(sel), len(sel))
            if sel:
                assert got["upper_bound"] == pytest.approx(upper(sum(sel), len(sel),
                                                                 confidence), rel=1e-10)
            else:
                assert got["violation_share"] is None
        all_kinds = [c for run in kinds[name] for c in run]
        for kind, code in KIND_CODES.items():
            sel = [f for f, c in zip(pooled, all_kinds) if c == code]
            assert (e["by_kind"][kind]["violations"],
                    e["by_kind"][kind]["samples"]) == (sum(sel), len(sel))
        episodes = sum(sum(1 for i, f in enumerate(run) if f and (i == 0 or not run[i - 1]))
                       for run in flags[name])
        assert e["episodes"] == episodes


def test_verdicts_and_the_note_name_the_state_and_where(campaign, capsys):
    result = run_json(campaign, capsys)
    states = result["states"]
    # p: 30 of 400 samples per run outside (7.5 %): exceeded, all in turns
    p = states["dp_radps"]
    assert p["violation_share"] == pytest.approx(0.075) and p["verdict"] == "exceeded"
    assert p["by_phase"]["turn"]["violations"] == p["violations"]
    assert p["mean_episode_s"] == pytest.approx(0.3)
    assert "dp_radps" in p["note"] and "100 % of the samples outside are in the turn phase" \
        in p["note"]
    # h: 3 of 1200 samples (bound 0.7 % at 0.99), in one run of 3 (run-unit bound > eps)
    assert states["dh_m"]["verdict"] == "met_if_independent" and states["dh_m"]["note"] is None
    assert states["dh_m"]["runs_with_violation"] == 1 and states["dh_m"]["worst_run"] == 1
    # u: only on run 0's feedback rows
    u = states["du_mps"]
    assert u["by_kind"]["feedback"]["violation_share"] == 1.0
    assert u["by_kind"]["hard"]["violations"] == 0
    assert states["dr_radps"]["violations"] == 0
    assert states["dr_radps"]["verdict"] == "met_if_independent"
    # a stricter epsilon: h's share (0.25 %) is below 0.003, its bound is not
    strict = run_json(campaign, capsys, "--epsilon", "0.003")
    assert strict["states"]["dh_m"]["verdict"] == "not_shown"
    assert "dh_m" in strict["states"]["dh_m"]["note"]
    assert any("correlated" in note for note in result["notes"])
    assert any("not completed" in note and "2" in note for note in result["notes"])


@pytest.mark.slow
def test_text_output_and_figure(campaign, capsys):
    assert main([str(campaign)]) == 0
    out = capsys.readouterr()
    lines = out.out.splitlines()
    assert any(line.split()[0] == "dp_radps" and line.endswith("exceeded") for line in lines
               if line.strip())
    assert "note: dp_radps: pooled upper bound" in out.out
    figure = campaign / "figures" / "guarantee.png"
    assert figure.stat().st_size > 10_000 and str(figure) in out.err


def test_campaign_toml_limits_the_runs_counted(campaign, capsys):
    """A folder may hold more run files than its campaign.toml's runs (a resumed smaller
    campaign): only those the summary counts are counted."""
    toml = campaign / "campaign.toml"
    toml.write_text(toml.read_text().replace("runs = 4", "runs = 2"))
    assert run_json(campaign, capsys)["runs"] == 2  # runs 0 and 1


@pytest.mark.parametrize("setup,args,needle", [
    (lambda d: None, ["{d}/missing"], "no such campaign folder"),
    (lambda d: None, ["{d}"], "no runs"),
    (lambda d: (d / "runs").mkdir(), ["{d}"], "no runs"),
    (None, ["{c}", "--confidence", "1.5"], "--confidence"),
    (None, ["{c}", "--confidence", "0"], "--confidence"),
    (None, ["{c}", "--confidence", "1"], "--confidence"),
    (None, ["{c}", "--confidence", "high"], "--confidence"),
    (None, ["{c}", "--epsilon", "-0.1"], "--epsilon"),
    (None, [], "RESULTS_DIR"),
])
def test_bad_input_exits_2_with_one_line(campaign, tmp_path, capsys, setup, args, needle):
    empty = tmp_path / "empty"
    empty.mkdir()
    if setup is not None:
        setup(empty)
    argv = [a.replace("{d}", str(empty)).replace("{c}", str(campaign)) for a in args]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("campaigns.experiments.guarantee: error:"), err
    assert needle in err


def test_only_failed_runs_and_cut_logs_are_bad_input(campaign, capsys):
    for index in (0, 1, 3):
        path = run_paths(campaign, index)[1]
        record = json.loads(path.read_text())
        path.write_text(json.dumps({**record, "status": "failed"}))
    assert main([str(campaign)]) == 2
    assert "no completed run" in capsys.readouterr().err
    path = run_paths(campaign, 0)[1]
    path.write_text(json.dumps({**json.loads(path.read_text()), "status": "completed"}))
    csv_path = run_paths(campaign, 0)[0]
    csv_path.write_text("time_s,phase\n0,2\n")
    assert main([str(campaign)]) == 2
    assert "no column du_mps" in capsys.readouterr().err


@pytest.mark.slow
def test_module_entry_point_no_traceback(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "campaigns.experiments.guarantee",
                           str(tmp_path / "x")], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert proc.stderr.count("\n") == 1
