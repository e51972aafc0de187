"""Shared fixtures: a small synthetic-model design (reduced settings, seconds to build)."""

from __future__ import annotations

import numpy as np
import pytest

from smpc_autopilot.design import design_smpc
from smpc_autopilot.settings import TABLE_II_LAT, TABLE_II_LONG, SMPCSettings
from smpc_autopilot.uncertainty import build_uncertain_models

from .synthetic_models import synthetic_linearize

SMALL = dict(horizon_steps=4, sample_count_override=400, interpolation_check_points=2,
             noise_long_halfwidth_si=tuple(0.05 * x for x in TABLE_II_LONG),
             noise_lat_halfwidth_si=tuple(0.05 * x for x in TABLE_II_LAT), seed=7)


@pytest.fixture(scope="session")
def small_settings() -> SMPCSettings:
    return SMPCSettings(**SMALL)


@pytest.fixture(scope="session")
def small_design(small_settings, tmp_path_factory):
    cache = tmp_path_factory.mktemp("smpc_cache")
    return design_smpc(small_settings, models_provider=synthetic_linearize, cache_dir=cache)


@pytest.fixture(scope="session")
def synthetic_models():
    return build_uncertain_models(synthetic_linearize, 0.3, 3, 0.1)


@pytest.fixture
def rng():
    return np.random.default_rng(12345)
