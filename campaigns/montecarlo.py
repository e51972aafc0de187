"""The Monte Carlo draw of a campaign: one :class:`RunSpec` per run.

Run ``i`` draws from ``numpy.random.default_rng(seed_i)`` with
``seed_i = SeedSequence(seed).spawn(N)[i].generate_state(1, uint64)[0] >> 1`` (63 bits, so
it fits any integer column): the spawn key of child ``i`` is ``(i,)`` whatever ``N``, so run
``i`` is the same in a 5-run and a 20-run campaign, and a run is reproduced from its own
``seed`` alone. In that generator, in this order:

* mass, cruise-speed and inertia factors ``~ U[1 - u, 1 + u]``,
* wind intensity ``~ U[-wind_max, +wind_max]`` m/s along the mission's fixed direction
  (with ``wind_draw = "fixed"`` the draw is made and replaced by ``wind_max``, so the
  turbulence seed that follows is the same as with the symmetric draw),
* the JSBSim turbulence seed ``~ U{1, ..., 2**31 - 1}``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from campaigns.settings import CampaignSettings

__all__ = ["RunSpec", "draw_run", "draw_runs", "run_seed"]


@dataclass(frozen=True)
class RunSpec:
    """The drawn parameters of one run (plain Python numbers: it pickles and is JSON-able).

    Attributes
    ----------
    index : int
        Run number in the campaign, from 0.
    seed : int
        The run's own seed; ``draw_run(index, seed, ...)`` gives this record back.
    mass_scale, speed_scale, inertia_scale : float
        Factors on the nominal mass, cruise speed (13.5 m/s) and inertia tensor.
    wind_mps : float
        Signed wind intensity along ``wind_to_deg``, m/s.
    wind_to_deg : float
        Wind direction (where the air goes), degrees clockwise from north.
    turbulence_seed : int
        Seed of JSBSim's Dryden turbulence (``atmosphere/randomseed``).
    """

    index: int
    seed: int
    mass_scale: float
    speed_scale: float
    inertia_scale: float
    wind_mps: float
    wind_to_deg: float
    turbulence_seed: int

    @property
    def wind_north_mps(self) -> float:
        """North component of the wind (toward), m/s."""
        return self.wind_mps * float(np.cos(np.radians(self.wind_to_deg)))

    @property
    def wind_east_mps(self) -> float:
        """East component of the wind (toward), m/s."""
        return self.wind_mps * float(np.sin(np.radians(self.wind_to_deg)))


def run_seed(campaign_seed: int, index: int) -> int:
    """Seed of run ``index``: child ``index`` of ``SeedSequence(campaign_seed)``."""
    child = np.random.SeedSequence(campaign_seed, spawn_key=(index,))
    return int(child.generate_state(1, dtype=np.uint64)[0] >> np.uint64(1))


def draw_run(index: int, seed: int, uncertainty: float, wind_max_mps: float,
             wind_to_deg: float, fixed_wind: bool = False) -> RunSpec:
    """Draw one run's parameters from its own seed (see the module docstring);
    ``fixed_wind``: the intensity is ``wind_max_mps``."""
    rng = np.random.default_rng(seed)
    lo, hi = 1.0 - uncertainty, 1.0 + uncertainty
    mass, speed, inertia = (float(x) for x in rng.uniform(lo, hi, size=3))
    wind = float(rng.uniform(-wind_max_mps, wind_max_mps))
    if fixed_wind:
        wind = float(wind_max_mps)
    turbulence_seed = int(rng.integers(1, 2**31 - 1, endpoint=True))
    return RunSpec(index=index, seed=seed, mass_scale=mass, speed_scale=speed,
                   inertia_scale=inertia, wind_mps=wind, wind_to_deg=float(wind_to_deg),
                   turbulence_seed=turbulence_seed)


def draw_runs(settings: CampaignSettings) -> tuple[RunSpec, ...]:
    """All runs of a campaign, from ``SeedSequence(settings.seed).spawn(settings.runs)``."""
    children = np.random.SeedSequence(settings.seed).spawn(settings.runs)
    specs = []
    for index, child in enumerate(children):
        seed = int(child.generate_state(1, dtype=np.uint64)[0] >> np.uint64(1))
        specs.append(draw_run(index, seed, settings.uncertainty, settings.wind_max_mps,
                              settings.wind_to_deg, settings.wind_draw == "fixed"))
    return tuple(specs)
