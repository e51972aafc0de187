"""Campaign settings: ranges, the five tables of campaign.toml (round trip, unknown keys,
out-of-range values, the two periods), resume conflicts, and what the SIL loop takes from
each table (plant, guidance, design cache, QP)."""

import dataclasses
import math

import pytest

from aircraft.battery import BatteryParameters
from aircraft.earth import GRAVITY_MPS2
from aircraft.plant import DivergenceLimits
from campaigns.settings import (TABLES, CampaignPlantSettings, CampaignSettings, QPSettings,
                                SettingsError, load_campaign)
from guidance.settings import GuidanceSettings
from smpc_autopilot.settings import SMPCSettings


def _settings(**kw):
    base = dict(scenario="landslide", mission_path="/x/landslide.plan")
    base.update(kw)
    return CampaignSettings(**base)


def _every_table_changed():
    return _settings(
        seed=7, runs=3, uncertainty=0.25, wind_max_mps=0.5, wind_to_deg=12.5,
        turbulence_w20_mps=0.0, max_sim_time_s=30.0, controller="lqmpc", controller_dt_s=0.01,
        mission_path='/a "quoted"\\path.plan', guidance="npfg", wind_draw="fixed",
        plant=CampaignPlantSettings(turbulence_model="tustin", turbulence_severity=5,
                                    battery=BatteryParameters(capacity_mah=4200.0,
                                                              model="paper"),
                                    limits=DivergenceLimits(min_airspeed_mps=4.0)),
        guidance_settings=GuidanceSettings(turn_rate_limit_dps=12.0, lead_turns=False,
                                           heading_kp=1.5),
        smpc=SMPCSettings(horizon_steps=9, q_lat_diag=(1.0, 2.0, 3.0, 4.0),
                          reduction_method="exact"),
        qp=QPSettings(backend="daqp", soft_fallback=("lateral",)))


def test_toml_round_trip_of_every_table(tmp_path):
    for s in (_settings(), _every_table_changed()):
        path = tmp_path / "campaign.toml"
        path.write_text(s.to_toml())
        assert load_campaign(path) == s
        text = path.read_text()
        for table in ("[campaign]", "[plant]", "[plant.battery]", "[plant.limits]",
                      "[guidance]", "[smpc]", "[qp]"):
            assert f"\n{table}\n" in text, table


def test_to_toml_writes_every_field_with_its_default():
    import tomllib

    data = tomllib.loads(_settings().to_toml())
    assert set(data) == set(TABLES)
    assert set(data["smpc"]) == {f.name for f in dataclasses.fields(SMPCSettings)}
    assert set(data["plant"]["battery"]) == {
        f.name for f in dataclasses.fields(BatteryParameters)}
    assert set(data["plant"]["limits"]) == {f.name for f in dataclasses.fields(DivergenceLimits)}
    # the two the campaign sets per run are left out of [guidance], all others written
    assert set(data["guidance"]) == {f.name for f in dataclasses.fields(GuidanceSettings)} - {
        "airspeed_mps", "guidance_period_s"}
    # the chip's policy
    assert data["qp"] == {"backend": "active_set", "soft_fallback": [], "max_iterations": 3,
                          "governor_bisections": 0}
    assert data["campaign"]["guidance"] == "paper"  # the law keeps its [campaign] key


@pytest.mark.parametrize("field,value", [
    ("runs", 0), ("runs", 2.5), ("seed", -1), ("uncertainty", 1.0), ("uncertainty", -0.1),
    ("wind_max_mps", -1.0), ("controller", "pid"), ("controller_dt_s", 0.015),
    ("controller_dt_s", 0.0), ("max_sim_time_s", -5.0), ("max_sim_time_s", float("nan")),
    ("guidance", "pid"), ("wind_draw", "gusty"),
])
def test_out_of_range_is_an_error(field, value):
    with pytest.raises(SettingsError, match=field.split("_")[0]):
        _settings(**{field: value})


@pytest.mark.parametrize("make, word", [
    (lambda: CampaignPlantSettings(turbulence_model="none"), "turbulence_model"),
    (lambda: CampaignPlantSettings(turbulence_severity=8), "turbulence_severity"),
    (lambda: QPSettings(backend="osqp"), "backend"),
    (lambda: QPSettings(soft_fallback=("yaw",)), "soft_fallback"),
    (lambda: QPSettings(soft_fallback=("lateral", "lateral")), "soft_fallback"),
    (lambda: _settings(guidance_settings=GuidanceSettings(airspeed_mps=15.0)), "airspeed_mps"),
    (lambda: _settings(guidance_settings=GuidanceSettings(guidance_period_s=0.2)),
     "guidance_period_s"),
])
def test_table_records_check_their_ranges(make, word):
    with pytest.raises(SettingsError, match=word):
        make()


def test_controller_dt_multiples_of_plant_step_accepted():
    assert _settings(controller_dt_s=0.05).controller_dt_s == 0.05
    assert _settings(controller_dt_s=0.01).controller_dt_s == 0.01


def test_the_design_period_is_the_controller_period(tmp_path):
    """The record keeps one period: [smpc] dt_s follows controller_dt_s (given or replaced);
    a file whose two periods differ is refused, one left out of [smpc] follows."""
    assert _settings(controller_dt_s=0.05).smpc.dt_s == 0.05
    assert _settings(smpc=SMPCSettings(dt_s=0.2)).smpc.dt_s == 0.1
    assert dataclasses.replace(_settings(), controller_dt_s=0.02).smpc.dt_s == 0.02
    path = tmp_path / "c.toml"
    head = '[campaign]\nscenario = "x"\nmission_path = "/m.plan"\ncontroller_dt_s = 0.05\n'
    path.write_text(head + "[smpc]\nhorizon_steps = 7\n")
    got = load_campaign(path)
    assert (got.smpc.dt_s, got.smpc.horizon_steps) == (0.05, 7)
    path.write_text(head + "[smpc]\ndt_s = 0.1\n")
    with pytest.raises(SettingsError) as info:
        load_campaign(path)
    assert str(path) in str(info.value) and "[smpc] dt_s" in str(info.value)
    assert "controller_dt_s" in str(info.value) and "\n" not in str(info.value)


_HEAD = '[campaign]\nscenario = "x"\nmission_path = "/m.plan"\n'


@pytest.mark.parametrize("text, words", [
    (_HEAD + "wind_gust = 3\n", ("[campaign]", "unknown key 'wind_gust'")),
    (_HEAD + "[plant]\nbatery = 1\n", ("[plant]", "unknown key 'batery'")),
    (_HEAD + "[plant.battery]\ncapacity = 1\n", ("[plant.battery]", "unknown key 'capacity'")),
    (_HEAD + "[guidance]\nproximity_radius = 20\n", ("[guidance]", "'proximity_radius'")),
    (_HEAD + "[smpc]\nhorizon = 5\n", ("[smpc]", "unknown key 'horizon'")),
    (_HEAD + "[qp]\nsolver = 'piqp'\n", ("[qp]", "unknown key 'solver'")),
    (_HEAD + "[autopilot]\nx = 1\n", ("unknown table or key 'autopilot'",)),
    (_HEAD + "[plant.limits]\nmin_airspeed_mps = -1\n", ("[plant.limits]",
                                                         "min_airspeed_mps")),
    (_HEAD + "[plant.battery]\nefficiency = 2\n", ("[plant.battery]", "efficiency")),
    (_HEAD + "[guidance]\nbank_limit_deg = 95\n", ("[guidance]", "bank_limit_deg")),
    (_HEAD + "[guidance]\nairspeed_mps = 15\n", ("[guidance] airspeed_mps", "per run")),
    (_HEAD + "[smpc]\nepsilon = 1.5\n", ("[smpc]", "epsilon")),
    (_HEAD + "[smpc]\nhorizon_steps = 2.5\n", ("[smpc] horizon_steps", "an integer")),
    (_HEAD + "[qp]\nbackend = 'osqp'\n", ("[qp]", "backend")),
    (_HEAD + "runs = 0\n", ("[campaign]", "runs")),
    ('[campaign]\nscenario = "x"\n', ("[campaign]", "missing key 'mission_path'")),
    ("[plant]\n", ("missing table [campaign]",)),
])
def test_file_errors_name_file_table_and_key(tmp_path, text, words):
    path = tmp_path / "c.toml"
    path.write_text(text)
    with pytest.raises(SettingsError) as info:
        load_campaign(path)
    message = str(info.value)
    assert message.startswith(f"{path}: ") and "\n" not in message, message
    for word in words:
        assert word in message, (word, message)


def test_resume_conflicts_compare_every_table():
    a = _settings(runs=5)
    assert a.resume_conflicts(_settings(runs=20)) == []
    assert a.resume_conflicts(_settings(seed=1)) == ["seed"]
    b = _settings(smpc=SMPCSettings(horizon_steps=9),
                  plant=CampaignPlantSettings(battery=BatteryParameters(capacity_mah=1.0)),
                  guidance_settings=GuidanceSettings(heading_kp=2.0),
                  qp=QPSettings(backend="daqp"))
    # horizon 9 blocks the default way, (1, 8): a conflict of its own
    assert a.resume_conflicts(b) == ["plant.battery.capacity_mah", "guidance.heading_kp",
                                     "smpc.horizon_steps", "smpc.input_blocks", "qp.backend"]
    assert b.flat()["smpc.horizon_steps"] == 9


def test_known_mass_scale_round_trips_and_is_checked(tmp_path):
    s = CampaignSettings(scenario="paddy", mission_path="campaigns/paddy.plan",
                         known_mass_scale=True)
    path = tmp_path / "campaign.toml"
    path.write_text(s.to_toml())
    assert load_campaign(path).known_mass_scale is True
    assert CampaignSettings(scenario="paddy", mission_path="x").known_mass_scale is False
    with pytest.raises(SettingsError, match="known_mass_scale"):
        CampaignSettings(scenario="paddy", mission_path="x", known_mass_scale=1)


@pytest.mark.slow
def test_trim_schedule_at_the_known_mass():
    """At the nominal mass the table is the linearization's trim; a heavier aircraft trims
    at more alpha and throttle and less (more nose-up) elevator at the same airspeed."""
    import numpy as np

    from aircraft.linear_models import linearize
    from campaigns.sil.loop import trim_schedule_at_mass

    nominal, heavy = trim_schedule_at_mass(1.0), trim_schedule_at_mass(1.3)
    lin = linearize(mass_scale=1.0, speed_scale=1.0).longitudinal
    x, u = nominal.at(float(lin.x_trim[0]))
    np.testing.assert_allclose(x, lin.x_trim, atol=1e-9)
    np.testing.assert_allclose(u, lin.u_trim, atol=1e-9)
    xh, uh = heavy.at(float(lin.x_trim[0]))
    assert xh[1] > x[1] + 0.02 and uh[0] > u[0] + 0.03 and uh[1] < u[1] - 0.02


def test_a_campaign_toml_of_one_table_is_the_papers(tmp_path):
    """Campaigns written before the other tables, the laws and the sensing key
    (tests/reference among them) read back as the paper's guidance, the symmetric wind
    draw, default tables and the true state they flew (the default sensing is now the
    EKF's)."""
    path = tmp_path / "c.toml"
    path.write_text('[campaign]\nscenario = "x"\nmission_path = "/m.plan"\n')
    settings = load_campaign(path)
    assert (settings.guidance, settings.wind_draw) == ("paper", "symmetric")
    assert settings == _settings(scenario="x", mission_path="/m.plan", sensing="ideal")
    assert _settings(scenario="x", mission_path="/m.plan").sensing == "estimated"
    assert _settings(guidance="l1").resume_conflicts(_settings()) == ["guidance"]


# ---------------------------------------------------------------------------- the SIL loop
def test_guidance_of_a_run_takes_the_table_and_lowers_the_turn_rate_when_fast():
    """The run's airspeed replaces the table's; the turn-rate limit is the table's unless
    0.9 g tan(bank_limit) / V is lower (a fast run)."""
    from campaigns.sil.loop import guidance_settings_for

    def reachable_dps(v, bank_deg=30.0):
        return math.degrees(GRAVITY_MPS2 * math.tan(math.radians(bank_deg)) / v)

    default = guidance_settings_for(13.5)
    assert default == GuidanceSettings()  # 20 deg/s < 0.9 x 24.0 deg/s
    fast = guidance_settings_for(17.5)
    assert fast.turn_rate_limit_dps == pytest.approx(0.9 * reachable_dps(17.5))  # 16.7
    table = GuidanceSettings(turn_rate_limit_dps=12.0, heading_kp=1.5, bank_limit_deg=25.0)
    slow, fast = guidance_settings_for(10.0, table), guidance_settings_for(17.5, table)
    assert (slow.airspeed_mps, slow.turn_rate_limit_dps, slow.heading_kp) == (10.0, 12.0, 1.5)
    assert fast.turn_rate_limit_dps == 12.0  # 0.9 x 14.4 deg/s at 25 deg bank is above it
    steep = guidance_settings_for(17.5, GuidanceSettings(turn_rate_limit_dps=22.0))
    assert steep.turn_rate_limit_dps == pytest.approx(0.9 * reachable_dps(17.5))


def test_plant_of_a_run_takes_the_plant_table():
    from campaigns.sil import loop as sil
    from campaigns.montecarlo import draw_runs

    plant = CampaignPlantSettings(turbulence_model="tustin", turbulence_severity=6,
                                  battery=BatteryParameters(capacity_mah=3000.0),
                                  limits=DivergenceLimits(max_abs_phi_rad=1.0))
    settings = _settings(mission_path="campaigns/landslide.plan", plant=plant, runs=1)
    spec = draw_runs(settings)[0]
    got = sil.plant_settings_for(settings, spec, sil.mission_for(settings.mission_path))
    assert got.battery == plant.battery and got.limits == plant.limits
    assert (got.wind.turbulence, got.wind.turbulence_severity) == ("tustin", 6)
    calm = dataclasses.replace(settings, turbulence_w20_mps=0.0)
    assert sil.plant_settings_for(calm, spec, sil.mission_for(
        settings.mission_path)).wind.turbulence == "none"
    default = sil.plant_settings_for(_settings(mission_path="campaigns/landslide.plan"), spec,
                                     sil.mission_for(settings.mission_path))
    assert default.battery == BatteryParameters() and default.limits == DivergenceLimits()


def test_the_design_cache_is_keyed_by_the_smpc_table(monkeypatch):
    """Two campaigns that differ only in [smpc] get two designs, each from its own settings;
    a shipped design is found by the campaign's settings."""
    from campaigns.sil import loop as sil

    asked = []

    def fake_design(smpc):
        asked.append(smpc)
        return ("design", smpc.horizon_steps)

    monkeypatch.setattr(sil, "_DESIGNS", {})
    monkeypatch.setattr("smpc_autopilot.design.design_smpc", fake_design)
    a = _settings()
    b = _settings(smpc=SMPCSettings(horizon_steps=9))
    assert sil.design_for(a) == ("design", 15) and sil.design_for(b) == ("design", 9)
    assert sil.design_for(a) == ("design", 15) and asked == [a.smpc, b.smpc]  # cached
    c = _settings(smpc=SMPCSettings(noise_scale=2.0))
    sil.install_design(c, "shipped")
    assert sil.design_for(c) == "shipped" and len(asked) == 2
    assert sil.design_for(_settings(controller="lqmpc", controller_dt_s=0.01)) is None


@pytest.mark.slow
def test_the_autopilot_takes_the_qp_table(monkeypatch, tmp_path):
    """[qp] backend and soft_fallback reach both loops of the SMPC autopilot (on a small
    design of the synthetic models, installed as a campaign's main process ships it)."""
    from campaigns.sil import loop as sil
    from smpc_autopilot.design import design_smpc
    from tests.smpc_autopilot.conftest import SMALL
    from tests.smpc_autopilot.synthetic_models import synthetic_linearize

    design = design_smpc(SMPCSettings(**SMALL), models_provider=synthetic_linearize,
                         cache_dir=tmp_path)
    monkeypatch.setattr(sil, "_DESIGNS", {})
    for qp, soft in ((QPSettings(backend="daqp", soft_fallback=("lateral",)), (False, True)),
                     (QPSettings(), (False, False))):   # the chip's: no soft QP
        settings = _settings(qp=qp)
        sil.install_design(settings, design)
        autopilot = sil.make_autopilot(settings)
        assert autopilot.long.qp.backend_name == autopilot.lat.qp.backend_name == qp.backend
        assert (autopilot.long.soft is not None, autopilot.lat.soft is not None) == soft
