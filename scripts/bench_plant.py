"""Cost of the plant: JSBSim steps per second bare, through :class:`Plant`, and with state reads.

All three are measured in one run on the same trimmed aircraft, so their ratios hold on a
shared, noisy machine even when the absolute rates do not.
"""

from __future__ import annotations

import time

from aircraft import properties as P
from aircraft.plant import Plant, PlantSettings

__all__ = ["run_benchmarks"]


def _best_of(repeats: int, fn) -> float:
    return min(fn() for _ in range(repeats))


def run_benchmarks(steps: int = 20000, repeats: int = 3) -> dict:
    """Steps per second of ``fdm.run()``, ``Plant.run`` and ``Plant.run`` + ``Plant.state``
    every 10 steps (the SIL loop's 10 Hz read), best of ``repeats``."""
    plant = Plant(PlantSettings())
    trim = plant.trim_command
    fdm = plant.fdm
    fdm[P.THROTTLE_CMD], fdm[P.ELEVATOR_CMD], fdm[P.AILERON_CMD] = trim.throttle, trim.elevator, 0.0

    def bare() -> float:
        run = fdm.run
        start = time.perf_counter()
        for _ in range(steps):
            run()
        return time.perf_counter() - start

    def through_plant() -> float:
        start = time.perf_counter()
        plant.run(trim, steps)
        return time.perf_counter() - start

    def with_state_reads() -> float:
        start = time.perf_counter()
        for _ in range(steps // 10):
            plant.run(trim, 10)
            plant.state  # noqa: B018 - the read is what is measured
        return time.perf_counter() - start

    t_bare, t_plant, t_state = (_best_of(repeats, fn) for fn in (bare, through_plant,
                                                                 with_state_reads))
    t_build = _best_of(repeats, lambda: _timed_build())
    return {
        "steps": steps,
        "bare_jsbsim_steps_per_s": steps / t_bare,
        "plant_steps_per_s": steps / t_plant,
        "plant_with_state_reads_steps_per_s": steps / t_state,
        "plant_over_bare": t_plant / t_bare,
        "plant_with_state_reads_over_bare": t_state / t_bare,
        "plant_build_and_trim_s": t_build,
    }


def _timed_build() -> float:
    start = time.perf_counter()
    Plant(PlantSettings())
    return time.perf_counter() - start
