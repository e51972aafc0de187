#!/usr/bin/env python3
"""Wings-level trim of the MH850: ``python scripts/trim.py --airspeed 13.5 --altitude 100 --json``."""

from __future__ import annotations

import json

from aircraft.battery import BATTERY_MODELS, BatteryParameters
from aircraft.model import ModelScales, load_fdm
from aircraft.trim import TrimError, trim_wings_level
from campaigns.cli import OneLineParser, fail, positive_float, scale_factor


def main(argv: list[str] | None = None) -> int:
    parser = OneLineParser(prog="trim.py", description=__doc__)
    parser.add_argument("--airspeed", type=positive_float, default=13.5, help="m/s (13.5)")
    parser.add_argument("--altitude", type=float, default=100.0, help="m above sea level (100)")
    parser.add_argument("--mass-scale", type=scale_factor, default=1.0)
    parser.add_argument("--inertia-scale", type=scale_factor, default=1.0)
    parser.add_argument("--battery-model", choices=BATTERY_MODELS, default="consistent")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    args = parser.parse_args(argv)
    if not 0.0 <= args.altitude <= 5000.0:
        fail(f"trim.py: --altitude must be in [0, 5000] m, got {args.altitude}")
    try:
        result = trim_wings_level(load_fdm(ModelScales(args.mass_scale, args.inertia_scale)),
                                  args.airspeed, args.altitude,
                                  BatteryParameters(model=args.battery_model))
    except TrimError as error:
        fail(f"trim.py: {error}")
    out = result.as_dict()
    if args.json:
        print(json.dumps(out))
    else:
        for key, value in out.items():
            print(f"{key:22s} {value}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
