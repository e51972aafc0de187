"""Plain sentences on a linear guarantee check's result
(:func:`~smpc_autopilot.validation.linear_check.linear_monte_carlo`).
"""

from __future__ import annotations

import math

from .binomial import clopper_pearson_upper
from .linear_check_settings import PREMISES

__all__ = ["linear_check_notes"]


def linear_check_notes(result: dict) -> list[str]:
    """Plain sentences on a
    :func:`~smpc_autopilot.validation.linear_check.linear_monte_carlo` result: every state
    and input whose bound exceeds epsilon, named with where its violations are (after a step
    the hard QP did not serve, at which step), and the premises' infeasible shares."""
    eps, notes = result["epsilon"], []
    runs, conf = result["settings"]["runs"], result["confidence"]
    floor = clopper_pearson_upper(0, runs, conf)
    if floor > eps:
        needed = math.ceil(math.log(1.0 - conf) / math.log(1.0 - eps))
        notes.append(f"With {runs} runs even a step with no run outside has the bound "
                     f"{floor:.4f} > epsilon {eps:g}: {needed} runs are needed to show epsilon "
                     f"at confidence {conf:g}.")
    for premise in PREMISES:
        res = result[premise]
        for part, table in (("closed loop", res["states"]),
                            ("prediction", res["prediction"]["states"]),
                            ("prediction input", res["prediction"]["inputs"])):
            for name, e in table.items():
                if e["upper_bound"] <= eps or e["violations"] == 0:
                    continue
                why = ""
                if "violations_after_fallback" in e:
                    why = (f"; {100 * e['violations_after_fallback'] / e['violations']:.0f} % "
                           "of its violations come after a step the hard QP did not serve "
                           "(K dx applied)")
                notes.append(f"{premise}, {part}: {name} upper bound {e['upper_bound']:.4f} > "
                             f"epsilon {eps:g} (share {e['violation_share']:.4f} at step "
                             f"{e['worst_step']}){why}.")
        for loop, inf in res["infeasible"].items():
            if inf["infeasible"]:
                notes.append(f"{premise}: the {loop} hard QP was not solved on "
                             f"{inf['infeasible']} of {inf['steps']} steps "
                             f"({100 * inf['infeasible_share']:.2f} %, in "
                             f"{inf['runs_with_infeasible']} of {res['runs']} runs): recursive "
                             "feasibility does not hold empirically; those steps apply K dx.")
    if all(e["upper_bound"] <= eps for premise in PREMISES
           for table in (result[premise]["states"], result[premise]["prediction"]["states"],
                         result[premise]["prediction"]["inputs"]) for e in table.values()):
        notes.append(f"Every state's and input's upper bound is within epsilon = {eps:g} at "
                     f"every step, under both premises.")
    return notes
