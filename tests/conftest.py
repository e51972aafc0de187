"""Fixtures shared by several test folders (session-scoped: built once per test session).

* ``small_settings``, ``small_design``: a small synthetic-model SMPC design (reduced settings,
  seconds to build), for the autopilot tests and the scripts' CLIs;
* ``corner_mission``, ``guidance_comparison``: a one-corner mission and a 2-run guidance
  comparison over it (paper, L1, NPFG at two wind levels), for the experiment and its table
  script.
"""

from __future__ import annotations

import pytest

from smpc_autopilot.design import design_smpc
from smpc_autopilot.settings import SMPCSettings
from tests.smpc_autopilot.synthetic_models import SMALL, synthetic_linearize

#: Wind levels of the guidance comparison fixture, m/s.
GUIDANCE_WINDS_MPS = (1.0, 6.0)


@pytest.fixture(scope="session")
def small_settings() -> SMPCSettings:
    return SMPCSettings(**SMALL)


@pytest.fixture(scope="session")
def small_design(small_settings, tmp_path_factory):
    cache = tmp_path_factory.mktemp("smpc_cache")
    return design_smpc(small_settings, models_provider=synthetic_linearize, cache_dir=cache)


@pytest.fixture(scope="session")
def corner_mission(tmp_path_factory):
    """150 m north, a right angle, 150 m east, at 100 m above home (about 25 s a run)."""
    from guidance.mission_files import mission_from_local, write_plan

    folder = tmp_path_factory.mktemp("mission")
    mission = mission_from_local((45.0, 9.0, 0.0), [(0.0, 0.0, 100.0), (150.0, 0.0, 100.0),
                                                    (150.0, 150.0, 100.0)], source="corner")
    return write_plan(mission, folder / "corner.plan")


@pytest.fixture(scope="session")
def guidance_comparison(corner_mission, tmp_path_factory):
    """``(exit code, output folder, argv)`` of ``compare_guidance`` over the corner mission."""
    from campaigns.experiments.compare_guidance import main

    out = tmp_path_factory.mktemp("cmp") / "out"
    argv = [str(corner_mission), "--runs", "2", "--wind", *map(str, GUIDANCE_WINDS_MPS),
            "--out", str(out), "--workers", "1", "--seed", "3"]
    code = main(argv)
    return code, out, argv
