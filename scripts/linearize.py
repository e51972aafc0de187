#!/usr/bin/env python3
"""Discrete linear models of the MH850 at 0.1 s: ``python scripts/linearize.py --json``."""

from __future__ import annotations

import json

import numpy as np

from aircraft.linear_models import linearize
from aircraft.trim import TrimError
from campaigns.cli import OneLineParser, fail, positive_float, scale_factor


def main(argv: list[str] | None = None) -> int:
    parser = OneLineParser(prog="linearize.py", description=__doc__)
    parser.add_argument("--mass-scale", type=scale_factor, default=1.0)
    parser.add_argument("--speed-scale", type=scale_factor, default=1.0)
    parser.add_argument("--inertia-scale", type=scale_factor, default=1.0)
    parser.add_argument("--dt", type=positive_float, default=0.1, help="sample time, s (0.1)")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    args = parser.parse_args(argv)
    try:
        models = linearize(args.mass_scale, args.speed_scale, args.inertia_scale, args.dt)
    except TrimError as error:
        fail(f"linearize.py: {error}")
    out = {}
    for name in ("longitudinal", "lateral"):
        loop = getattr(models, name)
        out[name] = loop.as_dict()
        out[name]["modes"] = [
            {"eigenvalue": [m.eigenvalue.real, m.eigenvalue.imag],
             "natural_frequency_radps": m.natural_frequency_radps,
             "damping_ratio": m.damping_ratio,
             "period_s": m.period_s if np.isfinite(m.period_s) else None}
            for m in loop.modes()]
    out["trim"] = models.trim.as_dict()
    if args.json:
        print(json.dumps(out, allow_nan=False))
    else:
        np.set_printoptions(precision=5, suppress=True, linewidth=120)
        for name in ("longitudinal", "lateral"):
            loop = getattr(models, name)
            print(f"{name}: x = {list(loop.states)}, u = {list(loop.inputs)}, dt = {loop.dt_s} s")
            print("A =\n", loop.A, "\nB =\n", loop.B)
            for m in loop.modes():
                print(f"  mode {m.eigenvalue:.4f}: wn {m.natural_frequency_radps:.3f} rad/s, "
                      f"zeta {m.damping_ratio:.3f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
