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
tens of minutes. Bad input exits 2 with one line.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

from campaigns.cli import RaisingParser, UsageError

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
    p.add_argument("--max-steps", type=int, default=40)
    p.add_argument("--settings", type=Path, default=None,
                   help="TOML file with an [smpc] table (a campaign.toml is one)")
    p.add_argument("--json", action="store_true")
    try:
        args = p.parse_args(argv)
        if args.max_steps < 1:
            raise UsageError("--max-steps must be at least 1")
        best_k = None
        if args.gain_json is not None:
            try:
                record = json.loads(args.gain_json.read_text())
                best_k = record[args.loop]["terminal_rpi"]["gain_search"]["best_K"]
            except OSError as exc:
                raise UsageError(f"{args.gain_json}: cannot read ({exc.strerror})") from None
            except json.JSONDecodeError as exc:
                raise UsageError(f"{args.gain_json}: not JSON ({exc})") from None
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


if __name__ == "__main__":
    sys.exit(main())
