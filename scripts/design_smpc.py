#!/usr/bin/env python
"""Offline SMPC design for both loops (cached): counts, times, K, spectral radius.

    python scripts/design_smpc.py [--epsilon 0.05 --delta 1e-3 --horizon 15] [--settings f.toml]
                                  [--samples N] [--reduction compress|exact] [--noise-scale S]
                                  [--cache-dir DIR] [--no-cache] [--search-gain N] --json

``--search-gain N`` adds, per loop, ``terminal_rpi.gain_search``: the smallest reach of the
noise over the box (and of the inputs over their margins) that a direct search over every
gain of K finds in N random restarts (:func:`smpc_autopilot.invariant.search_rpi_gain`;
about 20 minutes with the check below). Above 1, no K found could hold a terminal set
inside the box; at most 1, ``maximal_rpi_with_best_K`` says whether that K's maximal RPI
set under switching grid models is empty (it can be: the search's condition is necessary,
not sufficient).

Bad settings exit 2 with one line on stderr, nothing written.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

from campaigns.cli import OneLineParser


def main(argv=None) -> int:
    p = OneLineParser(prog="design_smpc", description=__doc__.splitlines()[0])
    p.add_argument("--settings", type=Path,
                   help="TOML file with an [smpc] table of SMPCSettings fields "
                        "(a campaign.toml is one)")
    p.add_argument("--epsilon", type=float)
    p.add_argument("--delta", type=float)
    p.add_argument("--horizon", type=int)
    p.add_argument("--samples", type=int, help="samples per constraint (default: the bound)")
    p.add_argument("--reduction", choices=("compress", "exact"))
    p.add_argument("--noise-scale", type=float)
    p.add_argument("--seed", type=int)
    p.add_argument("--cache-dir", type=Path, default=None,
                   help="design cache (default: $MH850_CACHE_DIR or ~/.cache/mh850/smpc)")
    p.add_argument("--no-cache", action="store_true", help="recompute even if cached")
    p.add_argument("--search-gain", type=int, default=0, metavar="N",
                   help="search every gain of K for the smallest noise reach, N restarts")
    p.add_argument("--json", action="store_true", help="print the JSON record")
    args = p.parse_args(argv)
    if args.search_gain < 0:
        sys.stderr.write("design_smpc: --search-gain must be >= 0\n")
        return 2

    from campaigns.config import SettingsError as FileError
    from campaigns.config import load_settings
    from smpc_autopilot.settings import SettingsError, SMPCSettings

    try:
        settings = (load_settings(args.settings, SMPCSettings, "smpc") if args.settings
                    else SMPCSettings())
        changes = {}
        for arg, field in (("epsilon", "epsilon"), ("delta", "delta"), ("horizon", "horizon_steps"),
                           ("samples", "sample_count_override"), ("reduction", "reduction_method"),
                           ("noise_scale", "noise_scale"), ("seed", "seed")):
            val = getattr(args, arg)
            if val is not None:
                changes[field] = val
        if changes:
            settings = settings.replace(**changes)
    except (SettingsError, FileError) as exc:
        sys.stderr.write(f"design_smpc: {exc}\n")
        return 2

    from smpc_autopilot.design import design_smpc
    from smpc_autopilot.gain import GainDesignError

    t0 = time.perf_counter()
    try:
        design = design_smpc(settings, cache_dir=args.cache_dir, use_cache=not args.no_cache)
    except (GainDesignError, ValueError) as exc:
        sys.stderr.write(f"design_smpc: {exc}\n")
        return 2
    wall = time.perf_counter() - t0
    record = {
        "longitudinal": design.longitudinal.summary(),
        "lateral": design.lateral.summary(),
        "cache": str(design.cache_path),
        "cache_hit": design.cache_hit,
        "wall_time_s": wall,
        "interpolation_error": design.info.get("interpolation_error"),
        "linearization_time_s": design.info.get("linearization_time_s"),
    }
    from smpc_autopilot.invariant import terminal_rpi_obstruction
    for name in ("longitudinal", "lateral"):
        # why recursive feasibility cannot be certified with this K, W and box (if it can't)
        record[name]["terminal_rpi"] = terminal_rpi_obstruction(getattr(design, name))
        if args.search_gain:
            record[name]["terminal_rpi"]["gain_search"] = _gain_search(
                getattr(design, name), args.search_gain)
    for name in ("longitudinal", "lateral"):
        if not record[name]["feasible_at_trim"]:
            sys.stderr.write(f"design_smpc: warning: {name} QP is infeasible at trim (the sampled "
                             "tightened sets are empty for this noise); every step will fall back\n")
    if args.json:
        print(json.dumps(record, indent=2))
    else:
        for name in ("longitudinal", "lateral"):
            s = record[name]
            print(f"{name}: N={s['samples_per_constraint']} sampled={s['constraints_sampled']} "
                  f"after={s['constraints_after_reduction']} time={s['design_time_s']:.1f}s "
                  f"rho_max={s['spectral_radius_max']:.4f} feasible_at_trim={s['feasible_at_trim']}")
        print(f"cache: {record['cache']} ({'hit' if design.cache_hit else 'computed'}, {wall:.2f} s)")
    return 0


def _gain_search(loop, restarts: int, max_iterations: int = 1500) -> dict:
    """The design's K and the best gain found against the noise's reach over the box."""
    import numpy as np

    from smpc_autopilot.invariant import (GainSearchSettings, rpi_reach_over_box,
                                          search_rpi_gain)

    noise = loop.info["noise_halfwidth_used"]
    margin = np.minimum(loop.u_max - loop.u_trim, loop.u_trim - loop.u_min)
    args = (loop.A_grid, loop.B_grid, noise, loop.state_box, margin)
    K, reach = search_rpi_gain(loop.K, *args, GainSearchSettings(
        restarts=restarts, seed=0, max_iterations=max_iterations))
    found = {"reach_of_design_K": rpi_reach_over_box(loop.K, *args), "best_reach": reach,
             "best_K": np.asarray(K).tolist(), "restarts": restarts}
    if reach <= 1.0:
        # necessary, not sufficient: is the maximal RPI set under switching models nonempty
        # inside the box and the input limits with that K?
        from smpc_autopilot.invariant import switching_maximal_rpi

        invariant = switching_maximal_rpi(loop, K, loop.state_box, max_steps=50)
        found["maximal_rpi_with_best_K"] = {"converged": invariant.converged,
                                            "empty": invariant.empty,
                                            "steps": invariant.steps}
    return found


if __name__ == "__main__":
    sys.exit(main())
