"""Campaign figures on a synthetic campaign folder: the soft-QP and feedback marks of
``states.png``, and logs written before the loop-kind columns."""

import json

import numpy as np
import pytest


from campaigns.figures import _mark_kinds, _spans, campaign_figures  # noqa: E402
from campaigns.sil.flight_log import COLUMNS, FlightLog  # noqa: E402
from campaigns.sil.loop_steps import KIND_CODES  # noqa: E402
from campaigns.metrics import compute_metrics  # noqa: E402
from campaigns.montecarlo import draw_runs  # noqa: E402
from campaigns.records import RunRecord, run_paths, write_summary  # noqa: E402
from campaigns.settings import CampaignSettings  # noqa: E402

ROWS = 300
COL = {name: i for i, name in enumerate(COLUMNS)}


def kind_log(index: int) -> FlightLog:
    """30 s north at 13.5 m/s; the lateral loop on the soft QP in rows 50..99, the
    longitudinal on the feedback in rows 120..139 and 200..204 (run 1 has none)."""
    data = np.zeros((ROWS, len(COLUMNS)))
    t = np.arange(ROWS) * 0.1
    data[:, COL["time_s"]] = t
    data[:, COL["north_m"]] = 13.5 * t
    data[:, COL["h_m"]] = 100.0
    data[:, COL["battery_soc_pct"]] = 100.0 - 0.01 * t
    data[:, COL["du_mps"]] = 0.5 * np.sin(t / 3.0 + index)
    data[:, COL["dh_m"]] = np.sin(t / 5.0 + index)
    data[:, COL["dphi_rad"]] = 0.05 * np.sin(t / 2.0 + index)
    data[:, COL["mission_done"]] = np.arange(ROWS) == ROWS - 1
    if index == 0:
        data[50:100, COL["loop_lat_kind"]] = KIND_CODES["soft"]
        data[120:140, COL["loop_long_kind"]] = KIND_CODES["feedback"]
        data[200:205, COL["loop_long_kind"]] = KIND_CODES["feedback"]
    return FlightLog(COLUMNS, data)


def old_log(index: int) -> FlightLog:
    """A log of the column list before the loop-kind columns."""
    log = kind_log(index)
    keep = [j for j, c in enumerate(COLUMNS) if c not in ("loop_long_kind", "loop_lat_kind")]
    return FlightLog(tuple(COLUMNS[j] for j in keep), log.data[:, keep])


def write_folder(out, log_fn, loop_steps: bool) -> CampaignSettings:
    from guidance.mission_files import mission_from_local, write_plan

    out.mkdir()
    plan = write_plan(mission_from_local((45.0, 9.0, 0.0), [(0.0, 0.0, 100.0),
                                                            (400.0, 0.0, 100.0)]),
                      out / "line.plan")
    settings = CampaignSettings(scenario="line", mission_path=str(plan), runs=2)
    (out / "runs").mkdir()
    for spec in draw_runs(settings):
        log = log_fn(spec.index)
        csv_path, json_path = run_paths(out, spec.index)
        log.write_csv(csv_path)
        extra = {"loop_steps": {"longitudinal": {"hard": 275, "soft": 0, "feedback": 25},
                                "lateral": {"hard": 250, "soft": 50, "feedback": 0}}
                 } if loop_steps else {}
        RunRecord(spec, "completed", "", 3.0, compute_metrics(log), extra).write(json_path)
    write_summary(out, settings)
    return settings


def test_spans_of_consecutive_rows():
    t = np.arange(6) * 0.1
    rows = np.array([False, True, True, False, False, True])
    np.testing.assert_allclose(_spans(t, rows), [(0.1, 0.2), (0.5, 0.1)], rtol=0, atol=1e-12)
    assert _spans(t, np.zeros(6, dtype=bool)) == []


def test_marks_one_point_per_row_served_by_each_fallback():
    import matplotlib.pyplot as plt

    logs = {0: kind_log(0), 1: kind_log(1)}
    fig, (lon, lat) = plt.subplots(2, 1)
    _mark_kinds(lon, logs, {i: log["dh_m"] for i, log in logs.items()}, "longitudinal")
    _mark_kinds(lat, logs, {i: log["dphi_rad"] for i, log in logs.items()}, "lateral")

    def points(ax, color):
        return sum(len(line.get_xdata()) for line in ax.lines if line.get_color() == color)

    assert (points(lon, "black"), points(lon, "magenta")) == (25, 0)
    assert (points(lat, "black"), points(lat, "magenta")) == (0, 50)
    line = next(line for line in lat.lines if line.get_color() == "magenta")
    np.testing.assert_allclose(line.get_ydata(), logs[0]["dphi_rad"][50:100])
    plt.close(fig)


@pytest.mark.slow
@pytest.mark.parametrize("log_fn, counted", [(kind_log, True), (old_log, False)])
def test_campaign_figures_run_with_and_without_kind_columns(tmp_path, log_fn, counted):
    import matplotlib.image

    out = tmp_path / "campaign"
    settings = write_folder(out, log_fn, counted)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["aggregate"]["loop_step_shares"]["lateral"]["soft"] == (
        pytest.approx(50 / 300) if counted else None)
    written = campaign_figures(out, settings)
    assert [p.name for p in written] == ["tracks.png", "states.png", "battery_compute.png"]
    for path in written:
        assert path.stat().st_size > 10_000
    height = matplotlib.image.imread(out / "figures" / "states.png").shape[0]
    # 8 in at 110 dpi, and 2 x 1.6 in more for the two strips of loop kinds below the
    # three panels, only when the logs have the kind columns
    assert height == (round(11.2 * 110) if counted else 8 * 110)
