"""``campaigns.experiments.compare_controllers`` on a short mission: both flights, table and 3D
figure."""

import json

import pytest

import smpc_autopilot.lqmpc  # noqa: E402,F401 - an import error fails, not skips

from campaigns.experiments.compare_controllers import comparison_spec, main  # noqa: E402
from campaigns.settings import CampaignSettings  # noqa: E402


def test_comparison_spec_is_nominal_with_the_given_wind():
    s = CampaignSettings(scenario="urban", mission_path="/m.plan", seed=3, wind_to_deg=30.0)
    spec = comparison_spec(s, 1.0)
    assert (spec.mass_scale, spec.speed_scale, spec.inertia_scale) == (1.0, 1.0, 1.0)
    assert spec.wind_mps == 1.0 and spec.wind_to_deg == 30.0
    assert spec == comparison_spec(s, 1.0)  # seeded: the same turbulence seed every time


@pytest.mark.slow
def test_short_comparison_writes_table_json_and_3d_figure(tmp_path, capsys):
    from guidance.mission_files import mission_from_local, write_plan

    plan = write_plan(mission_from_local((45.0, 9.0, 0.0), [(0.0, 0.0, 100.0),
                                                            (300.0, 0.0, 100.0)]),
                      tmp_path / "line.plan")
    out = tmp_path / "cmp"
    code = main([str(plan), "--out", str(out), "--max-sim-time", "10", "--workers", "2"])
    assert code == 0
    result = json.loads((out / "comparison.json").read_text())
    rows = result["controllers"]
    assert rows["smpc"]["controller_dt_s"] == 0.1 and rows["lqmpc"]["controller_dt_s"] == 0.01
    for row in rows.values():
        assert row["status"] == "completed"
        assert row["sim_time_s"] == pytest.approx(10.0, abs=0.1)
    table = (out / "comparison.md").read_text()
    assert table == capsys.readouterr().out
    assert "| quantity | SMPC at 0.1 s | LQMPC at 0.01 s |" in table
    assert "battery left [%]" in table and "autopilot compute per simulated s [%]" in table
    assert (out / "trajectory_3d.png").stat().st_size > 10_000
    assert (out / "runs" / "smpc.csv").is_file() and (out / "runs" / "lqmpc.csv").is_file()
    # loop steps count every step, the LQMPC's ten per log row included: t = 0 .. 10 s
    from campaigns.sil.flight_log import read_log

    for name, steps in (("smpc", 101), ("lqmpc", 1001)):
        log = read_log(out / "runs" / f"{name}.csv")
        assert len(log) == 101 and int(log["qp_solves"].sum()) == steps
        counts = rows[name]["loop_steps"]
        assert {loop: sum(c.values()) for loop, c in counts.items()} == {
            "longitudinal": steps, "lateral": steps}
    assert "| lateral steps: hard QP / soft QP / feedback [%] |" in table


def test_bad_input_exits_2(tmp_path, capsys):
    assert main(["nowhere", "--out", str(tmp_path / "o")]) == 2
    assert capsys.readouterr().err.count("\n") == 1
    assert not (tmp_path / "o").exists()
    for option in ("--smpc-dt", "--lqmpc-dt"):
        assert main(["paddy", option, "-1", "--out", str(tmp_path / "o")]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and f"{option}: expected a multiple" in err, err
        assert not (tmp_path / "o").exists()
