"""Fixtures of the autopilot tests (the small synthetic design itself is in tests/conftest.py)."""

from __future__ import annotations

import numpy as np
import pytest

from smpc_autopilot.uncertainty import build_uncertain_models

from .synthetic_models import SMALL, synthetic_linearize  # noqa: F401 - SMALL for tests



@pytest.fixture(scope="session")
def synthetic_models():
    return build_uncertain_models(synthetic_linearize, 0.3, 3, 0.1)


@pytest.fixture
def rng():
    return np.random.default_rng(12345)
