"""The design's records: the info records read by attribute and as mappings, their round
trip through the cache file, the constraint rows, and the autopilots' operating point."""

import dataclasses

import numpy as np
import pytest

from smpc_autopilot.autopilot import SMPCAutopilot, TwoLoopAutopilot
from smpc_autopilot.constraint_rows import ConstraintRows
from smpc_autopilot.design_cache import OFFLINE_MODULES, load_design
from smpc_autopilot.loop_design import DesignInfo, LoopDesignInfo


def test_info_reads_by_attribute_and_as_a_read_only_mapping(small_design):
    info = small_design.longitudinal.info
    assert isinstance(info, LoopDesignInfo)
    assert info["counts_by_kind"] is info.counts_by_kind
    assert info.get("noise_halfwidth_used") == info.noise_halfwidth_used
    assert info.get("no_such_field") is None and "no_such_field" not in info
    with pytest.raises(KeyError):
        info["no_such_field"]
    assert dict(info) == info.to_dict() and len(info) == len(dataclasses.fields(info))
    with pytest.raises(dataclasses.FrozenInstanceError):
        info.feasible_at_trim = False
    assert isinstance(small_design.info, DesignInfo)
    assert small_design.info["grid_models"] == small_design.longitudinal.A_grid.shape[0]
    with pytest.raises(TypeError):
        LoopDesignInfo.from_dict({**info.to_dict(), "no_such_field": 1})


def test_the_cache_file_gives_back_the_records(small_design, small_settings):
    loaded = load_design(small_design.cache_path, small_settings, small_design.key)
    assert loaded.cache_hit and loaded.info == small_design.info
    for a, b in ((small_design.longitudinal, loaded.longitudinal),
                 (small_design.lateral, loaded.lateral)):
        assert b.info == a.info and isinstance(b.info, LoopDesignInfo)
        for name in ("G_v", "G_t", "G_x", "G_ax", "G_u", "h", "K", "S"):
            assert np.array_equal(getattr(a, name), getattr(b, name))


def test_every_new_design_module_is_in_the_cache_key():
    assert {"design.py", "design_cache.py", "loop_design.py", "loop_problem.py",
            "constraint_rows.py", "feasibility.py"} <= set(OFFLINE_MODULES)


def test_constraint_rows_stack_and_select_in_order():
    rows = ConstraintRows(n=2, m=1, decisions=3)
    rows.add("state", np.arange(5.0), 1.0)
    rows.add("input", -np.arange(5.0), 2.0, ax=np.ones(2), at=np.full(3, 0.5),
             gu=np.array([1.0]))
    s = rows.stacked()
    assert len(rows) == len(s) == 2
    assert np.array_equal(s.G_x, [[0, 1], [0, -1]]) and np.array_equal(s.G_v[1], [-2, -3, -4])
    assert np.array_equal(s.G_ax, [[0, 0], [1, 1]]) and np.array_equal(s.G_t[1], [0.5] * 3)
    assert np.array_equal(s.G_u, [[0.0], [1.0]]) and s.kinds.tolist() == ["state", "input"]
    picked = s.select(np.array([1]))
    assert picked.h.tolist() == [2.0] and picked.kinds.tolist() == ["input"]


def test_operating_point_is_the_autopilots_own_memo_of_its_schedule(small_design):
    ap = SMPCAutopilot(small_design)
    assert isinstance(ap, TwoLoopAutopilot)
    schedule = ap.trim_schedule
    u = float(schedule.airspeed_mps[0])
    first = ap.operating_point(u)
    assert all(a is b for a, b in zip(ap.operating_point(u), first))  # the last lookup, kept
    assert all(np.array_equal(a, b) for a, b in zip(first, schedule.at(u)))
    other = dataclasses.replace(schedule, x_long=schedule.x_long + 1.0)
    ap.trim_schedule = other                          # a replaced schedule is looked up anew
    assert np.array_equal(ap.operating_point(u)[0], other.at(u)[0])
    assert not np.array_equal(ap.operating_point(u)[0], first[0])
    ap.trim_schedule = None
    x_op, u_op = ap.operating_point(u)
    assert x_op is small_design.longitudinal.x_trim and u_op is small_design.longitudinal.u_trim
