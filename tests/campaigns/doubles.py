"""Test doubles of the autopilot: a run whose plant departs, for the failure handling of the
campaign runner and of the live vehicle (the production loop has no fault switch).

``python -m tests.campaigns.doubles ARGS`` is ``python -m campaigns.fly ARGS`` whose first
flight is flown by :class:`DivergingAutopilot`.
"""

from __future__ import annotations

import dataclasses
import sys

from aircraft.plant import Command

#: Idle throttle, elevator and aileron at full travel (+0.2): the plant rolls and pitches
#: away and raises its divergence error within seconds.
DEPARTING_COMMAND = Command(throttle=0.0, elevator=0.2, aileron=0.2)


class DivergingAutopilot:
    """The campaign's own autopilot, stepped as usual (so its records and loop-step counts
    are real), whose command is replaced by :data:`DEPARTING_COMMAND`."""

    def __init__(self, settings) -> None:
        from campaigns.sil.loop import make_autopilot

        self._inner = make_autopilot(settings)
        self.period_s = self._inner.period_s

    def step(self, x_long, x_lat, reference):
        return dataclasses.replace(self._inner.step(x_long, x_lat, reference),
                                   command=DEPARTING_COMMAND)

    @property
    def fallback_counts(self) -> dict:
        return self._inner.fallback_counts

    @property
    def loop_steps(self) -> dict:
        return self._inner.loop_steps


@dataclasses.dataclass(frozen=True)
class DivergeRun:
    """``autopilot_for`` of a campaign: run ``index`` departs, the others fly their own
    autopilot (picklable, so that pool and Dask workers get it)."""

    index: int

    def __call__(self, settings, spec):
        return DivergingAutopilot(settings) if spec.index == self.index else None


class DivergeFirstFlight:
    """``autopilot_for`` of the live vehicle: its first flight departs, later ones do not."""

    def __init__(self) -> None:
        self.calls = 0

    def __call__(self, settings, spec):
        self.calls += 1
        return DivergingAutopilot(settings) if self.calls == 1 else None


if __name__ == "__main__":
    from campaigns.fly import main

    sys.exit(main(sys.argv[1:], autopilot_for=DivergeFirstFlight()))
