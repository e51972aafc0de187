"""Campaign settings: ranges, TOML round trip, unknown keys, resume conflicts."""

import pytest

from campaigns.settings import CampaignSettings, SettingsError


def _settings(**kw):
    base = dict(scenario="landslide", mission_path="/x/landslide.plan")
    base.update(kw)
    return CampaignSettings(**base)


def test_toml_round_trip(tmp_path):
    s = _settings(seed=7, runs=3, uncertainty=0.25, wind_max_mps=0.5, wind_to_deg=12.5,
                  turbulence_w20_mps=0.0, max_sim_time_s=30.0, controller="lqmpc",
                  controller_dt_s=0.01, mission_path='/a "quoted"\\path.plan',
                  guidance="npfg", wind_draw="fixed")
    path = tmp_path / "campaign.toml"
    path.write_text(s.to_toml())
    assert CampaignSettings.from_toml(path) == s


@pytest.mark.parametrize("field,value", [
    ("runs", 0), ("runs", 2.5), ("seed", -1), ("uncertainty", 1.0), ("uncertainty", -0.1),
    ("wind_max_mps", -1.0), ("controller", "pid"), ("controller_dt_s", 0.015),
    ("controller_dt_s", 0.0), ("max_sim_time_s", -5.0), ("max_sim_time_s", float("nan")),
    ("guidance", "pid"), ("wind_draw", "gusty"),
])
def test_out_of_range_is_an_error(field, value):
    with pytest.raises(SettingsError, match=field.split("_")[0]):
        _settings(**{field: value})


def test_controller_dt_multiples_of_plant_step_accepted():
    assert _settings(controller_dt_s=0.05).controller_dt_s == 0.05
    assert _settings(controller_dt_s=0.01).controller_dt_s == 0.01


def test_unknown_key_is_an_error(tmp_path):
    path = tmp_path / "c.toml"
    path.write_text(_settings().to_toml() + "wind_gust = 3\n")
    with pytest.raises(SettingsError, match="unknown key 'wind_gust'"):
        CampaignSettings.from_toml(path)


def test_missing_required_key(tmp_path):
    path = tmp_path / "c.toml"
    path.write_text('[campaign]\nscenario = "x"\n')
    with pytest.raises(SettingsError, match="mission_path"):
        CampaignSettings.from_toml(path)


def test_resume_conflicts_ignore_run_count():
    a = _settings(runs=5)
    assert a.resume_conflicts(_settings(runs=20)) == []
    assert a.resume_conflicts(_settings(seed=1)) == ["seed"]


def test_known_mass_scale_round_trips_and_is_checked(tmp_path):
    from campaigns.settings import CampaignSettings, SettingsError

    s = CampaignSettings(scenario="paddy", mission_path="campaigns/paddy.plan",
                         known_mass_scale=True)
    path = tmp_path / "campaign.toml"
    path.write_text(s.to_toml())
    assert CampaignSettings.from_toml(path).known_mass_scale is True
    assert CampaignSettings(scenario="paddy", mission_path="x").known_mass_scale is False
    with pytest.raises(SettingsError, match="known_mass_scale"):
        CampaignSettings(scenario="paddy", mission_path="x", known_mass_scale=1)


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


def test_a_campaign_toml_without_guidance_or_wind_draw_is_the_papers(tmp_path):
    """Campaigns written before the laws could be chosen (tests/reference among them) read
    back as the paper's guidance with the symmetric wind draw."""
    path = tmp_path / "c.toml"
    path.write_text('[campaign]\nscenario = "x"\nmission_path = "/m.plan"\n')
    settings = CampaignSettings.from_toml(path)
    assert (settings.guidance, settings.wind_draw) == ("paper", "symmetric")
    assert _settings(guidance="l1").resume_conflicts(_settings()) == ["guidance"]
