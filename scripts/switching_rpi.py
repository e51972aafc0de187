#!/usr/bin/env python3
"""Whether a gain's maximal RPI set under switching grid models fits a (widened) state box.

    python scripts/switching_rpi.py --loop lateral [--gain-json design.json]
        [--box-scale p=1.7 --box-scale r=1.7] [--max-steps 40] [--settings f.toml] [--json]

For one loop of the offline design (cached; ``--settings`` as in ``design_smpc.py``) and a
gain K, the design's own or the best one a ``python scripts/design_smpc.py --search-gain N
--json`` found (``--gain-json``: that command's output, ``terminal_rpi.gain_search.best_K``),
it prints the fixed-model reach of the noise over the box (and of the inputs over their
margins, :func:`smpc_autopilot.invariant.rpi_reach_over_box`: at most 1 is necessary) and
the maximal RPI set's iteration under switching models inside the box and the input limits
(:func:`smpc_autopilot.invariant.switching_maximal_rpi`): converged (a certificate for
that K and box), empty (none exists for them) or neither within ``--max-steps``. Each
``--box-scale STATE=S`` multiplies that state's half-width by S. The iteration's LPs can take
tens of minutes.

    python scripts/switching_rpi.py --loop lateral --ellipsoid [--lmi-gain]
        [--widen p,r] [--gain-json design.json] [--box-scale ...] [--json]

``--ellipsoid`` instead asks how far the box must be widened for a robustly invariant
ellipsoid under the same switching models, noise and input margins
(:func:`smpc_autopilot.invariant_ellipsoid.invariant_ellipsoid`, semidefinite programs, a
minute or two): a sufficient certificate, so its scale is an upper bound on the widening a
certificate needs. ``--lmi-gain`` designs K with the ellipsoid; ``--widen`` names the states
widened (default all; the others keep their box). Bad input exits 2 with one line.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

from campaigns.cli import RaisingParser, UsageError, read_json

PROG = "switching_rpi"


def _scales(items: list[str], states: tuple) -> dict:
    out = {}
    for item in items:
        name, sep, value = item.partition("=")
        if not sep or name not in states:
            raise UsageError(f"--box-scale: expected STATE=S with STATE one of "
                             f"{', '.join(states)}, got {item!r}")
        try:
            scale = float(value)
        except ValueError:
            raise UsageError(f"--box-scale {item!r}: {value!r} is not a number") from None
        if not scale > 0:
            raise UsageError(f"--box-scale {item!r}: the scale must be positive")
        out[name] = scale
    return out


def main(argv=None) -> int:
    p = RaisingParser(prog=PROG, description=__doc__.splitlines()[0])
    p.add_argument("--loop", choices=("longitudinal", "lateral"), required=True)
    p.add_argument("--gain-json", type=Path, default=None,
                   help="JSON of design_smpc.py --search-gain N --json (default: the design's K)")
    p.add_argument("--box-scale", action="append", default=[], metavar="STATE=S")
    p.add_argument("--max-steps", type=int, default=None,
                   help="of the maximal-RPI iteration (default 40; not with --ellipsoid)")
    p.add_argument("--settings", type=Path, default=None,
                   help="TOML file with an [smpc] table (a campaign.toml is one)")
    p.add_argument("--ellipsoid", action="store_true",
                   help="the smallest widening with a robustly invariant ellipsoid")
    p.add_argument("--lmi-gain", action="store_true",
                   help="with --ellipsoid: design K with the ellipsoid")
    p.add_argument("--widen", default=None, metavar="STATE[,STATE...]",
                   help="with --ellipsoid: the states widened (default all)")
    p.add_argument("--json", action="store_true")
    try:
        args = p.parse_args(argv)
        if args.max_steps is not None and args.ellipsoid:
            raise UsageError("--max-steps is the maximal-RPI iteration's: not with --ellipsoid")
        args.max_steps = 40 if args.max_steps is None else args.max_steps
        if args.max_steps < 1:
            raise UsageError("--max-steps must be at least 1")
        if (args.lmi_gain or args.widen is not None) and not args.ellipsoid:
            raise UsageError("--lmi-gain and --widen go with --ellipsoid")
        if args.lmi_gain and args.gain_json is not None:
            raise UsageError("--lmi-gain designs K: it takes no --gain-json")
        best_k = None
        if args.gain_json is not None:
            record = read_json(args.gain_json)
            try:
                best_k = record[args.loop]["terminal_rpi"]["gain_search"]["best_K"]
            except (KeyError, TypeError):
                raise UsageError(f"{args.gain_json}: no {args.loop}.terminal_rpi.gain_search."
                                 "best_K (run design_smpc.py with --search-gain N --json)"
                                 ) from None
        from campaigns.config import SettingsError as FileError
        from campaigns.config import load_settings
        from smpc_autopilot.settings import SettingsError, SMPCSettings

        try:
            settings = (load_settings(args.settings, SMPCSettings, "smpc") if args.settings
                        else SMPCSettings())
        except (SettingsError, FileError) as exc:
            raise UsageError(str(exc)) from None
        from smpc_autopilot.design import design_smpc

        loop = getattr(design_smpc(settings), args.loop)
        scales = _scales(args.box_scale, tuple(loop.states))
        widened = None
        if args.widen is not None:
            names = [name.strip() for name in args.widen.split(",")]
            unknown = [name for name in names if name not in loop.states]
            if unknown:
                raise UsageError(f"--widen: expected states among {', '.join(loop.states)}, "
                                 f"got {args.widen!r}")
            widened = [loop.states.index(name) for name in names]
    except UsageError as exc:
        print(f"{PROG}: error: {' '.join(str(exc).split())}", file=sys.stderr)
        return 2

    import numpy as np

    from smpc_autopilot.invariant import rpi_reach_over_box, switching_maximal_rpi

    K = np.asarray(loop.K if best_k is None else best_k, float)
    if K.shape != np.asarray(loop.K).shape:
        print(f"{PROG}: error: the gain in {args.gain_json} is {K.shape}, the {args.loop} "
              f"loop needs {np.asarray(loop.K).shape}", file=sys.stderr)
        return 2
    box = np.array([loop.state_box[i] * scales.get(name, 1.0)
                    for i, name in enumerate(loop.states)])
    margin = np.minimum(loop.u_max - loop.u_trim, loop.u_trim - loop.u_min)
    if args.ellipsoid:
        return _ellipsoid(args, loop, None if args.lmi_gain else K, box, margin, widened)
    reach = rpi_reach_over_box(K, loop.A_grid, loop.B_grid, loop.info["noise_halfwidth_used"],
                               box, margin)
    t0 = time.perf_counter()
    invariant = switching_maximal_rpi(loop, K, box, max_steps=args.max_steps)
    result = {"loop": args.loop, "gain": "design" if best_k is None else str(args.gain_json),
              "K": K.tolist(), "box": dict(zip(loop.states, box.tolist())),
              "fixed_model_reach": reach, "converged": invariant.converged,
              "empty": invariant.empty, "steps": invariant.steps, "rows": len(invariant.h),
              "time_s": time.perf_counter() - t0}
    if args.json:
        print(json.dumps(result))
    else:
        verdict = ("converged: a certificate for this K and box" if invariant.converged
                   else "empty: no RPI set for this K inside this box" if invariant.empty
                   else f"undecided after {invariant.steps} steps")
        print(f"{args.loop}, {result['gain']} K, box {result['box']}: fixed-model reach "
              f"{reach:.3f}; switching maximal RPI {verdict} ({invariant.steps} steps, "
              f"{len(invariant.h)} rows, {result['time_s']:.1f} s)")
    return 0


def _ellipsoid(args, loop, K, box, margin, widened) -> int:
    """``--ellipsoid``: the certificate's scale, printed (module docstring)."""
    import numpy as np

    from smpc_autopilot.invariant import rpi_reach_over_box
    from smpc_autopilot.invariant_ellipsoid import invariance_violation, invariant_ellipsoid

    noise = loop.info["noise_halfwidth_used"]
    t0 = time.perf_counter()
    cert = invariant_ellipsoid(loop.A_grid, loop.B_grid, noise, box, margin, K,
                               scaled_states=widened)
    seconds = time.perf_counter() - t0
    states = list(loop.states)
    gain = ("LMI" if K is None else "design" if args.gain_json is None
            else str(args.gain_json))
    result = {"loop": args.loop, "method": "ellipsoid", "gain": gain,
              "box": dict(zip(states, box.tolist())),
              "widened": [states[j] for j in (widened if widened is not None
                                              else range(len(states)))],
              "found": cert.found, "scale": cert.scale if cert.found else None,
              "contraction": cert.contraction if cert.found else None,
              "half_width_over_box": (dict(zip(states, cert.half_width_over_box.tolist()))
                                      if cert.found else None),
              "K": np.asarray(cert.K).tolist() if cert.found or K is not None else None,
              # the given K's fixed-model reach: a lower bound of the widening it needs
              "fixed_model_reach": (None if K is None else rpi_reach_over_box(
                  K, loop.A_grid, loop.B_grid, noise, box, margin)),
              "lmi_min_eigenvalue": cert.lmi_min_eigenvalue if cert.found else None,
              "sampled_violation": (invariance_violation(cert, loop.A_grid, loop.B_grid, noise)
                                    if cert.found else None),
              "solves": cert.solves, "time_s": seconds}
    if args.json:
        print(json.dumps(result))
    elif cert.found:
        widths = ", ".join(f"{k} {v:.2f}" for k, v in result["half_width_over_box"].items())
        print(f"{args.loop}, {gain} K: a robustly invariant ellipsoid fits the box widened "
              f"{cert.scale:.2f} x in {', '.join(result['widened'])} (half-widths over the "
              f"box: {widths}; lambda {cert.contraction:.3f}; {cert.solves} SDPs, "
              f"{result['time_s']:.0f} s)")
    else:
        kept = [name for name in states if name not in result["widened"]]
        print(f"{args.loop}, {gain} K: no robustly invariant ellipsoid found, at any widening "
              f"of {', '.join(result['widened'])}, with the inputs inside their margins"
              + (f" and {', '.join(kept)} inside the box" if kept else "")
              + f", for the {cert.solves} contractions tried (not a proof that none exists; "
              f"{result['time_s']:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
