"""The model-provider protocol: the aircraft's linearization and the synthetic wing have it."""

import numpy as np

from smpc_autopilot.design import default_models_provider
from smpc_autopilot.models import ModelProvider

from .synthetic_models import synthetic_linearize


def test_both_providers_have_the_protocol_and_give_the_loops_models():
    for provider in (default_models_provider(), synthetic_linearize):
        assert isinstance(provider, ModelProvider)
        models = provider(mass_scale=1.1, speed_scale=0.9, inertia_scale=1.0, dt_s=0.1)
        for loop, n, m in ((models.longitudinal, 5, 2), (models.lateral, 4, 1)):
            assert np.shape(loop.A) == (n, n) and np.shape(loop.B) == (n, m)
            assert len(loop.states) == n and len(loop.inputs) == m
            assert loop.dt_s == 0.1
    assert default_models_provider().fingerprint.startswith("aircraft:")
    assert not isinstance(42, ModelProvider)
