"""The settings of the linear guarantee check (:mod:`~smpc_autopilot.validation.linear_check`):
its two premises on how q is drawn, the settings record and its error.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["PREMISES", "LinearCheckError", "LinearCheckSettings"]

#: The two premises of the check
#: (:func:`~smpc_autopilot.validation.linear_check.linear_monte_carlo`): how q is drawn.
PREMISES: dict[str, str] = {
    "iid": "q drawn i.i.d. at every step (the theory's premise)",
    "fixed": "q drawn once per run and held (the flight's premise)",
}


class LinearCheckError(ValueError):
    """A setting of the linear guarantee check is out of range (one line, names it)."""


@dataclass(frozen=True)
class LinearCheckSettings:
    """Settings of :func:`~smpc_autopilot.validation.linear_check.linear_monte_carlo`.

    Attributes
    ----------
    runs : int
        Independent runs per premise (the unit of every bound).
    steps : int
        Closed-loop steps per run (prediction steps 1 .. steps); 0: the design's horizon T.
    start_fraction : float
        Start states are drawn uniformly in ``start_fraction * box`` (Table III's box) and
        kept when the hard QP is feasible there: uniform on that box's part of the
        first-step set (the states from which the QP with D and D_R is feasible).
    confidence : float
        Of the one-sided Clopper-Pearson bounds, in (0, 1).
    seed : int
        Root of ``SeedSequence(seed).spawn(runs)``: run i's start states, q and w come from
        child i, whatever the number of runs or workers.
    backend : str
        QP solver, ``"piqp"`` or ``"daqp"``.
    max_start_draws : int
        Draws allowed to find one feasible start state of a loop.
    """

    runs: int = 1000
    steps: int = 0
    start_fraction: float = 0.25
    confidence: float = 0.99
    seed: int = 0
    backend: str = "piqp"
    max_start_draws: int = 10_000

    def __post_init__(self) -> None:
        if isinstance(self.runs, bool) or not isinstance(self.runs, int) or self.runs < 1:
            raise LinearCheckError(f"runs: expected an integer >= 1, got {self.runs!r}")
        if isinstance(self.steps, bool) or not isinstance(self.steps, int) or self.steps < 0:
            raise LinearCheckError(f"steps: expected an integer >= 0 (0: the horizon), "
                                   f"got {self.steps!r}")
        if not (math.isfinite(self.start_fraction) and 0.0 < self.start_fraction <= 1.0):
            raise LinearCheckError(f"start-fraction: expected a number in (0, 1], "
                                   f"got {self.start_fraction!r}")
        if not (0.0 < self.confidence < 1.0):
            raise LinearCheckError(f"confidence: expected a number in (0, 1), "
                                   f"got {self.confidence!r}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise LinearCheckError(f"seed: expected an integer >= 0, got {self.seed!r}")
        if self.backend not in ("piqp", "daqp"):
            raise LinearCheckError(f"backend: expected piqp or daqp, got {self.backend!r}")
        if self.max_start_draws < 1:
            raise LinearCheckError(f"max_start_draws: expected >= 1, got {self.max_start_draws}")
