"""Loop steps by kind: the kind of each ``fallback_kind``, the counter, pooling and shares."""

import pytest

from aircraft.plant import Command
from campaigns.sil.loop_steps import (KIND_CODES, KINDS, LOOPS, NO_AUTOPILOT, LoopStepCounts,
                                      describe_shares, empty_counts, kind_code, kind_of, pooled,
                                      shares)


def output(long_kind: str, lat_kind: str):
    """An autopilot output whose loops were served as named (the real record types)."""
    from smpc_autopilot import autopilot

    def record(kind):
        return autopilot.LoopStepRecord(status="SOLVED" if not kind else "INFEASIBLE",
                                        iterations=3, solve_time_s=1e-4, fallback=bool(kind),
                                        fallback_kind=kind, du=(0.0,), dx=(0.0,))
    return autopilot.AutopilotOutput(Command(0.5, 0.0, 0.0),
                                     record(long_kind), record(lat_kind))


def test_every_fallback_kind_has_a_kind_and_a_code():
    assert [kind_of(k) for k in ("", "soft_qp", "linear_feedback")] == list(KINDS)
    assert [kind_code(k) for k in ("", "soft_qp", "linear_feedback")] == [0, 1, 2]
    assert KIND_CODES == {"hard": 0, "soft": 1, "feedback": 2} and NO_AUTOPILOT == -1
    with pytest.raises(ValueError, match="unknown loop step fallback_kind 'tube'"):
        kind_of("tube")


def test_counter_counts_each_loop_by_kind():
    counts = LoopStepCounts()
    for kinds in [("", ""), ("", "soft_qp"), ("linear_feedback", "soft_qp"),
                  ("", "linear_feedback")]:
        counts.add(output(*kinds))
    assert counts.steps == 4
    assert counts.to_dict() == {"longitudinal": {"hard": 3, "soft": 0, "feedback": 1},
                                "lateral": {"hard": 1, "soft": 2, "feedback": 1}}
    snapshot = counts.to_dict()
    counts.add(output("", ""))
    assert snapshot["longitudinal"]["hard"] == 3  # to_dict is a copy, not a view


def test_pooled_skips_runs_without_counts_and_shares_are_fractions():
    a = {"longitudinal": {"hard": 8, "soft": 0, "feedback": 2},
         "lateral": {"hard": 5, "soft": 4, "feedback": 1}}
    b = {"longitudinal": {"hard": 10, "soft": 0, "feedback": 0},
         "lateral": {"hard": 10, "soft": 0, "feedback": 0}}
    total = pooled([a, None, b])
    assert total == {"longitudinal": {"hard": 18, "soft": 0, "feedback": 2},
                     "lateral": {"hard": 15, "soft": 4, "feedback": 1}}
    frac = shares(total)
    assert frac["longitudinal"] == {"hard": 0.9, "soft": 0.0, "feedback": 0.1}
    assert frac["lateral"] == pytest.approx({"hard": 0.75, "soft": 0.2, "feedback": 0.05},
                                            rel=1e-12)
    for loop in LOOPS:
        assert sum(frac[loop].values()) == pytest.approx(1.0, rel=1e-12)
    assert shares(empty_counts()) == {loop: dict.fromkeys(KINDS) for loop in LOOPS}
    assert pooled([]) == empty_counts()


def test_describe_shares_is_one_line_in_percent():
    line = describe_shares(shares(pooled([{"longitudinal": {"hard": 3, "soft": 0,
                                                            "feedback": 1},
                                           "lateral": {"hard": 1, "soft": 3,
                                                       "feedback": 0}}])))
    assert line == ("loop steps served by the hard QP: longitudinal 75.0 %, lateral 25.0 % "
                    "(soft QP 0.0 %, 75.0 %; linear feedback 25.0 %, 0.0 %)")
    assert "n/a" in describe_shares(shares(empty_counts()))


def test_status_code_of_each_way_a_step_is_served():
    """The log's qp_*_status codes come from the record, not from parsing solver text."""
    from smpc_autopilot.autopilot import OUTSIDE_DOMAIN, QP_STATUS_CODES, LoopStepRecord

    def record(status, kind):
        return LoopStepRecord(status=status, iterations=3, solve_time_s=1e-4,
                              fallback=bool(kind), fallback_kind=kind, du=(0.0,), dx=(0.0,))

    assert record("PIQP_SOLVED", "").status_code == QP_STATUS_CODES["solved"] == 0
    assert record("SOFT_OPTIMAL", "").status_code == 0       # DAQP's solved-within-tolerance
    assert record("PIQP_PRIMAL_INFEASIBLE", "soft_qp").status_code == 1
    assert record("INFEASIBLE", "linear_feedback").status_code == 1
    assert record(OUTSIDE_DOMAIN, "soft_qp").status_code == 2
