#!/usr/bin/env python3
"""How far each loop is from a certified recursive feasibility: the maximal robust positively
invariant set of u = K dx inside Table III's box and the input limits, for the noise box W
scaled by alpha, and the largest alpha for which it is not empty (bisection).

    python scripts/invariance_margin.py [--loops lateral,longitudinal] [--json]

The set is that of :func:`smpc_autopilot.invariant.maximal_rpi` (every grid model, q free to
change at every step). At the design's W (alpha = 1) a non-empty set would certify recursive
feasibility of the paper's step; ``alpha_max`` < 1 says by how much the measured noise is too
large for K and the box.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from aircraft.cli import OneLineParser  # noqa: E402


def constraint_polytope(loop) -> tuple[np.ndarray, np.ndarray]:
    """X = {|dx| <= box, u_min <= u_trim + K dx <= u_max} as H dx <= h."""
    n = loop.n
    I = np.eye(n)
    box = np.asarray(loop.state_box, float)
    H = np.vstack([I, -I, loop.K, -loop.K])
    h = np.concatenate([box, box, loop.u_max - loop.u_trim, loop.u_trim - loop.u_min])
    return H, h


def rpi_at(loop, alpha: float, max_steps: int):
    from smpc_autopilot.invariant import maximal_rpi

    Acl = loop.A_grid + np.einsum("gij,jk->gik", loop.B_grid, loop.K)
    H, h = constraint_polytope(loop)
    noise = alpha * np.asarray(loop.info["noise_halfwidth_used"], float)
    return maximal_rpi(Acl, H, h, noise, np.asarray(loop.state_box, float), max_steps=max_steps)


def margin(loop, bisections: int, max_steps: int) -> dict:
    """RPI at alpha = 1, and the largest alpha in [0, 1] with a non-empty, converged set."""
    t0 = time.perf_counter()
    at_one = rpi_at(loop, 1.0, max_steps)
    record = {"alpha_1": {"empty": at_one.empty, "converged": at_one.converged,
                          "steps": at_one.steps, "rows": int(len(at_one.h))}}
    if at_one.empty or not at_one.converged:
        lo, hi = 0.0, 1.0
        for _ in range(bisections):
            mid = 0.5 * (lo + hi)
            s = rpi_at(loop, mid, max_steps)
            if not s.empty and s.converged:
                lo = mid
            else:
                hi = mid
        record["alpha_max"] = lo
        record["alpha_max_upper"] = hi
    else:
        record["alpha_max"] = 1.0
    record["time_s"] = time.perf_counter() - t0
    return record


def main(argv: list[str] | None = None) -> int:
    parser = OneLineParser(prog="invariance_margin.py", description=__doc__)
    parser.add_argument("--loops", default="lateral,longitudinal")
    parser.add_argument("--bisections", type=int, default=6)
    parser.add_argument("--max-steps", type=int, default=60)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    loops = [x.strip() for x in args.loops.split(",") if x.strip()]
    bad = [x for x in loops if x not in ("lateral", "longitudinal")]
    if bad or not loops:
        parser.error(f"--loops: unknown loop {bad[0] if bad else '(none)'!r}; "
                     "expected lateral, longitudinal")
    if args.bisections < 1 or args.max_steps < 1:
        parser.error("--bisections and --max-steps must be at least 1")
    from smpc_autopilot.design import design_smpc

    design = design_smpc()
    out = {name: margin(getattr(design, name), args.bisections, args.max_steps)
           for name in loops}
    if args.json:
        print(json.dumps(out))
    else:
        for name, r in out.items():
            a1 = r["alpha_1"]
            print(f"{name}: at the design's W the maximal RPI set is "
                  f"{'empty' if a1['empty'] else ('converged' if a1['converged'] else 'not converged')}"
                  f" after {a1['steps']} steps; largest noise scale with a non-empty set: "
                  f"{r['alpha_max']:.3f} ({r['time_s']:.0f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
