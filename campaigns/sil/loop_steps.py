"""Loop steps by kind: which law served each step of the autopilot's two loops.

At every controller step each loop (longitudinal, lateral) is served by one of three laws,
named by ``fallback_kind`` of its :class:`smpc_autopilot.autopilot.LoopStepRecord` (the
LQMPC uses the same record and the same loop controller):

* ``hard``: the QP with the design's hard constraints solved (``fallback_kind == ""``);
* ``soft``: it did not (infeasible, solver failure, or ``dx`` outside the design domain)
  and the soft-constrained QP solved (``"soft_qp"``);
* ``feedback``: neither; the unconstrained feedback ``u = sat(u_trim + K dx)`` was applied
  (``"linear_feedback"``).

Where it is recorded:

* the log columns ``loop_long_kind`` and ``loop_lat_kind`` hold :data:`KIND_CODES` of the
  last step at or before each 10 Hz row (:data:`NO_AUTOPILOT` when no autopilot flew).
  The SMPC steps at 0.1 s, one step per row; the LQMPC at 0.01 s steps ten times per row
  and the row shows only the last one, so counts are never taken from these columns;
* :class:`LoopStepCounts` counts every step as it is flown; a run record's ``loop_steps``
  is its :meth:`~LoopStepCounts.to_dict`,
  ``{"longitudinal": {"hard": N, "soft": N, "feedback": N}, "lateral": {...}}``;
* :func:`pooled` and :func:`shares` sum the counts of several runs and give each kind's
  fraction of all steps of a loop (the campaign summary's ``loop_steps`` and
  ``loop_step_shares``).
"""

from __future__ import annotations

from campaigns.tables import percent

__all__ = ["LOOPS", "KINDS", "KIND_CODES", "NO_AUTOPILOT", "kind_of", "kind_code",
           "LoopStepCounts", "empty_counts", "pooled", "shares", "describe_shares"]

#: The autopilot's loops, in the order of ``AutopilotOutput``.
LOOPS: tuple[str, ...] = ("longitudinal", "lateral")
#: What served a loop step, best first.
KINDS: tuple[str, ...] = ("hard", "soft", "feedback")
#: Codes of the log's ``loop_*_kind`` columns.
KIND_CODES: dict[str, int] = {"hard": 0, "soft": 1, "feedback": 2}
#: Code of the ``loop_*_kind`` columns when no autopilot ran (fault injection).
NO_AUTOPILOT = -1

#: ``LoopStepRecord.fallback_kind`` -> kind.
_FALLBACK_KINDS = {"": "hard", "soft_qp": "soft", "linear_feedback": "feedback"}


def kind_of(fallback_kind: str) -> str:
    """The kind (``hard``, ``soft``, ``feedback``) of a ``LoopStepRecord.fallback_kind``.

    Raises
    ------
    ValueError
        A ``fallback_kind`` this module does not know (a new fallback of the autopilot must
        be given a kind here, not be counted as something else).
    """
    try:
        return _FALLBACK_KINDS[fallback_kind]
    except KeyError:
        raise ValueError(f"unknown loop step fallback_kind {fallback_kind!r}: expected one "
                         f"of {sorted(_FALLBACK_KINDS)}") from None


#: ``LoopStepRecord.fallback_kind`` -> log code (one lookup: every log row takes two).
_FALLBACK_CODES = {fallback: KIND_CODES[kind] for fallback, kind in _FALLBACK_KINDS.items()}


def kind_code(fallback_kind: str) -> int:
    """The log code (:data:`KIND_CODES`) of a ``LoopStepRecord.fallback_kind``; raises as
    :func:`kind_of` for one it does not know."""
    code = _FALLBACK_CODES.get(fallback_kind)
    return KIND_CODES[kind_of(fallback_kind)] if code is None else code


def empty_counts() -> dict:
    """``{"longitudinal": {"hard": 0, "soft": 0, "feedback": 0}, "lateral": {...}}``."""
    return {loop: dict.fromkeys(KINDS, 0) for loop in LOOPS}


class LoopStepCounts:
    """Steps of each loop by kind, counted at every step of the autopilot."""

    __slots__ = ("_long", "_lat")

    def __init__(self) -> None:
        self._long = dict.fromkeys(KINDS, 0)
        self._lat = dict.fromkeys(KINDS, 0)

    def add(self, output) -> None:
        """Count one autopilot step (an ``AutopilotOutput``: both loops)."""
        self._long[kind_of(output.longitudinal.fallback_kind)] += 1
        self._lat[kind_of(output.lateral.fallback_kind)] += 1

    @property
    def steps(self) -> int:
        """Autopilot steps counted (each counts once in each loop)."""
        return sum(self._long.values())

    def to_dict(self) -> dict:
        """The counts as a new JSON-able dict (see the module docstring)."""
        return {"longitudinal": dict(self._long), "lateral": dict(self._lat)}


def _is_counts(value) -> bool:
    return (isinstance(value, dict) and set(value) == set(LOOPS)
            and all(isinstance(value[loop], dict) and set(value[loop]) == set(KINDS)
                    and all(isinstance(value[loop][k], int) for k in KINDS)
                    for loop in LOOPS))


def pooled(counts: list) -> dict:
    """Sum of several runs' counts (same shape); entries that are not counts (``None``:
    a run record without them) are skipped."""
    total = empty_counts()
    for one in counts:
        if not _is_counts(one):
            continue
        for loop in LOOPS:
            for kind in KINDS:
                total[loop][kind] += one[loop][kind]
    return total


def shares(counts: dict) -> dict:
    """Each kind's fraction of all steps of its loop, ``{"longitudinal": {"hard": f, ...},
    ...}``; ``None`` for a loop without steps."""
    out = {}
    for loop in LOOPS:
        n = sum(counts[loop].values())
        out[loop] = {kind: (counts[loop][kind] / n if n else None) for kind in KINDS}
    return out


def describe_shares(loop_shares: dict) -> str:
    """One line of :func:`shares`, e.g. ``loop steps served by the hard QP: longitudinal
    97.0 %, lateral 71.3 % (soft QP 0.0 %, 25.1 %; linear feedback 3.0 %, 3.6 %)``."""
    def pct(loop, kind):
        value = (loop_shares.get(loop) or {}).get(kind)
        return percent(value, ".1f", unit=" %")

    hard = ", ".join(f"{loop} {pct(loop, 'hard')}" for loop in LOOPS)
    soft = ", ".join(pct(loop, "soft") for loop in LOOPS)
    feedback = ", ".join(pct(loop, "feedback") for loop in LOOPS)
    return (f"loop steps served by the hard QP: {hard} "
            f"(soft QP {soft}; linear feedback {feedback})")
