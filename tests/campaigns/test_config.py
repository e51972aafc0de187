"""The one settings reader (campaigns.config) on the project's settings records: the
guidance's, the SMPC design's, the tolerances' and a nested one, against its contract
(unknown key, missing key, int -> float, list -> tuple, sub-tables, the record's own check
as one line naming file and table)."""

import math
from dataclasses import dataclass, field

import pytest

from campaigns.compare.tolerances import DEFAULT_TOLERANCES_PATH, Tolerances, load_tolerances
from campaigns.config import (SettingsError, load_settings, read_toml, settings_from_table,
                              table_to_toml)
from guidance.settings import GuidanceSettings
from smpc_autopilot.settings import SMPCSettings


@dataclass(frozen=True)
class _Inner:
    gain: float = 1.0

    def __post_init__(self):
        if not self.gain > 0:
            raise ValueError(f"gain: expected > 0, got {self.gain!r}")


@dataclass(frozen=True)
class _Outer:
    name: str
    count: int = 2
    ratio: float = 0.5
    on: bool = True
    widths_m: tuple[float, ...] = (1.0, 2.0)
    inner: _Inner = field(default_factory=_Inner)


def _one_line_error(call, *words):
    with pytest.raises(SettingsError) as info:
        call()
    message = str(info.value)
    assert "\n" not in message, message
    for word in words:
        assert word in message, (word, message)
    return message


@pytest.mark.parametrize("obj", [
    _Outer(name='a "quoted" \\ name\n', count=-3, ratio=math.inf, on=False,
           widths_m=(0.1, 1e-7, 3e16), inner=_Inner(gain=2.5)),
    _Outer(name="ü"),
])
def test_round_trip_with_sub_table(tmp_path, obj):
    path = tmp_path / "o.toml"
    path.write_text(table_to_toml("outer", obj))
    assert "[outer.inner]" in path.read_text()
    assert load_settings(path, _Outer, "outer") == obj


def test_ints_become_floats_and_lists_tuples():
    got = settings_from_table(_Outer, {"name": "x", "ratio": 2, "widths_m": [1, 2, 3],
                                       "inner": {"gain": 3}}, source="f.toml", name="outer")
    assert got == _Outer(name="x", ratio=2.0, widths_m=(1.0, 2.0, 3.0), inner=_Inner(3.0))
    assert isinstance(got.ratio, float) and isinstance(got.widths_m, tuple)
    assert all(isinstance(w, float) for w in got.widths_m) and isinstance(got.inner.gain, float)


@pytest.mark.parametrize("table, words", [
    ({"name": "x", "colour": 1}, ("f.toml", "[outer]", "unknown key 'colour'")),
    ({}, ("f.toml", "[outer]", "missing key 'name'")),
    ({"name": "x", "count": 2.5}, ("[outer] count", "an integer")),
    ({"name": "x", "count": True}, ("[outer] count", "an integer")),
    ({"name": "x", "ratio": "half"}, ("[outer] ratio", "a number", "'half'")),
    ({"name": "x", "on": 1}, ("[outer] on", "true or false")),
    ({"name": 3}, ("[outer] name", "a string")),
    ({"name": "x", "widths_m": 1.0}, ("[outer] widths_m", "a list")),
    ({"name": "x", "widths_m": [1.0, "b"]}, ("[outer] widths_m[1]", "a number")),
    ({"name": "x", "inner": 1.0}, ("[outer.inner]", "a table")),
    ({"name": "x", "inner": {"gian": 1.0}}, ("[outer.inner]", "unknown key 'gian'")),
    ({"name": "x", "inner": {"gain": -1.0}}, ("f.toml: [outer.inner] gain: expected > 0",)),
])
def test_errors_are_one_line_naming_file_table_and_key(table, words):
    _one_line_error(lambda: settings_from_table(_Outer, table, source="f.toml", name="outer"),
                    *words)


def test_fixed_fields_are_not_read_from_the_table():
    got = settings_from_table(_Outer, {"name": "x"}, source="f", name="outer",
                              fixed={"count": 9})
    assert got.count == 9
    _one_line_error(lambda: settings_from_table(_Outer, {"name": "x", "count": 1}, source="f",
                                                name="outer", fixed={"count": 9}),
                    "unknown key 'count'")


@pytest.mark.parametrize("text, words", [
    ("[outer\n", ("not valid TOML",)),
    ('name = "x"\n', ("unknown key outside any table 'name'", "[outer]")),
    ("[other]\nx = 1\n", ("missing table [outer]",)),
])
def test_file_errors(tmp_path, text, words):
    path = tmp_path / "o.toml"
    path.write_text(text)
    _one_line_error(lambda: load_settings(path, _Outer, "outer"), str(path), *words)


def test_missing_and_unreadable_file(tmp_path):
    _one_line_error(lambda: read_toml(tmp_path / "none.toml"), "no such file")
    (tmp_path / "bin.toml").write_bytes(b"\xff\xfe[")
    _one_line_error(lambda: read_toml(tmp_path / "bin.toml"), "not valid TOML")


# ---------------------------------------------------------------------------- the records
def test_guidance_settings_from_a_guidance_table(tmp_path):
    path = tmp_path / "g.toml"
    path.write_text("[guidance]\nairspeed_mps = 15\nwind_correction = false\n")
    got = load_settings(path, GuidanceSettings, "guidance")
    assert got == GuidanceSettings(airspeed_mps=15.0, wind_correction=False)
    path.write_text("[guidance]\nturn_rate_limit_dps = 30.0\n")  # > g tan 30 / V = 24 deg/s
    _one_line_error(lambda: load_settings(path, GuidanceSettings, "guidance"), str(path),
                    "[guidance] turn_rate_limit_dps")


def test_smpc_settings_from_an_smpc_table_beside_other_tables(tmp_path):
    path = tmp_path / "s.toml"
    path.write_text("[campaign]\nseed = 1\n[smpc]\nhorizon_steps = 5\n"
                    "q_lat_diag = [1, 2, 3, 4]\n")
    got = load_settings(path, SMPCSettings, "smpc")
    assert got == SMPCSettings(horizon_steps=5, q_lat_diag=(1.0, 2.0, 3.0, 4.0))
    path.write_text("[smpc]\nhorizon_step = 5\n")
    _one_line_error(lambda: load_settings(path, SMPCSettings, "smpc"),
                    "[smpc] unknown key 'horizon_step'")
    path.write_text("[smpc]\nq_lat_diag = [1, 2, 3]\n")
    _one_line_error(lambda: load_settings(path, SMPCSettings, "smpc"),
                    "[smpc] q_lat_diag: expected 4 values")


def test_tolerances_file_and_errors(tmp_path):
    assert load_tolerances(DEFAULT_TOLERANCES_PATH) == Tolerances() == Tolerances.default()
    path = tmp_path / "tol.toml"
    path.write_text("[tolerances]\nmission_time_s = 5\nprogress_m = inf\n")
    tol = load_tolerances(path)
    assert tol.mission_time_s == 5.0 and math.isinf(tol.progress_m)
    for text, word in [("[tolerances]\nfoo_m = 1\n", "unknown key 'foo_m'"),
                       ("[tolerances]\ncte_rms_m = -1\n", "[tolerances] cte_rms_m"),
                       ("[tolerances]\n[other]\n", "unknown table 'other'")]:
        path.write_text(text)
        _one_line_error(lambda: load_tolerances(path), str(path), word)
