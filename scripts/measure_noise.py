#!/usr/bin/env python3
"""One-step residuals of the 0.1 s linear models in the JSBSim plant, the measured noise box W.

``python scripts/measure_noise.py --duration-s 600 --turbulence-w20-mps 1 --wind-mps 1 --seed 1``

Flies wings-level straight at trim in Dryden turbulence (held there by an LQR and a small
seeded input excitation) and prints, per state, the percentiles of
``|w| = |dx+ - A dx - B du|``, the 99th percentile over the paper's Table II half-width and
the 99th percentile of what the autopilot's disturbance observer leaves of it (``p99-obs``);
``--json`` prints one record instead.  See :mod:`aircraft.residuals`.  ``--sensing
estimated`` reads the state from the navigation EKF on the sensor models
(:mod:`campaigns.sil.sensing`, seeded by ``--seed``): the residuals are then the
estimate's, the noise of a design flown with ``sensing = "estimated"``.
"""

from __future__ import annotations

import argparse
import json
import math

from aircraft.plant import PlantDivergence
from aircraft.residuals import (
    ResidualFlightSettings,
    ResidualMeasurement,
    measure_residuals,
)
from aircraft.trim import TrimError
from aircraft.wind import TURBULENCE_TYPES
from campaigns.cli import OneLineParser, fail, positive_float, scale_factor
from campaigns.settings import SENSING

PROG = "measure_noise.py"
_DEFAULTS = ResidualFlightSettings()


def _non_negative_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not (value >= 0.0 and math.isfinite(value)):
        raise argparse.ArgumentTypeError(f"must be a number >= 0, got {text}")
    return value


def _seed(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a non-negative integer, got {text!r}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected a non-negative integer, got {text}")
    return value


def _parser() -> OneLineParser:
    parser = OneLineParser(prog=PROG, description=__doc__.splitlines()[0])
    add = parser.add_argument
    add("--duration-s", type=positive_float, default=_DEFAULTS.duration_s,
        help=f"counted flight time, s ({_DEFAULTS.duration_s:g})")
    add("--warmup-s", type=_non_negative_float, default=_DEFAULTS.warmup_s,
        help=f"flown first, not counted, s ({_DEFAULTS.warmup_s:g})")
    add("--turbulence", choices=tuple(TURBULENCE_TYPES), default=_DEFAULTS.turbulence)
    add("--turbulence-w20-mps", type=_non_negative_float,
        default=_DEFAULTS.turbulence_wind_20ft_mps,
        help=f"Dryden W20, m/s; 0 is calm air ({_DEFAULTS.turbulence_wind_20ft_mps:g})")
    add("--wind-mps", type=_non_negative_float, default=_DEFAULTS.wind_mps,
        help=f"steady wind, m/s ({_DEFAULTS.wind_mps:g})")
    add("--wind-toward-deg", type=float, default=_DEFAULTS.wind_toward_deg,
        help=f"where the wind blows toward, deg from north ({_DEFAULTS.wind_toward_deg:g})")
    add("--heading-deg", type=float, default=_DEFAULTS.heading_deg,
        help="heading of the straight flight, deg from north; JSBSim orients the Dryden "
             f"gusts (and the roll/pitch gust rates) by the wind's azimuth "
             f"({_DEFAULTS.heading_deg:g}: across the default wind)")
    add("--seed", type=_seed, default=_DEFAULTS.seed, help="turbulence and excitation seed")
    add("--mass-scale", type=scale_factor, default=1.0)
    add("--speed-scale", type=scale_factor, default=1.0)
    add("--inertia-scale", type=scale_factor, default=1.0)
    add("--excitation-throttle", type=_non_negative_float,
        default=_DEFAULTS.excitation_throttle, help="half-width, fraction")
    add("--excitation-elevator", type=_non_negative_float,
        default=_DEFAULTS.excitation_elevator, help="half-width, normalized travel")
    add("--excitation-aileron", type=_non_negative_float,
        default=_DEFAULTS.excitation_aileron, help="half-width, normalized travel")
    add("--sensing", choices=SENSING, default="ideal",
        help="the true state (ideal) or the EKF's estimate from the sensor models")
    add("--json", action="store_true", help="print one JSON record")
    return parser


def _print_table(result: ResidualMeasurement) -> None:
    s = result.settings
    print(f"{result.sensing} state: {result.samples} samples of {s.dt_s:g} s after "
          f"{s.warmup_s:g} s warm-up; "
          f"{s.turbulence} W20 {s.turbulence_wind_20ft_mps:g} m/s, wind {s.wind_mps:g} m/s "
          f"toward {s.wind_toward_deg:g} deg, heading {s.heading_deg:g} deg; seed {s.seed} "
          f"(turbulence seed {result.turbulence_seed}); scales mass {s.mass_scale:g}, "
          f"speed {s.speed_scale:g}, inertia {s.inertia_scale:g}; "
          f"saturated samples {result.saturated_samples}")
    header = (f"{'loop':13s} {'state':6s} {'unit':6s} {'p50':>10s} {'p90':>10s} {'p99':>10s} "
              f"{'max':>10s} {'mean':>11s} {'Table II':>9s} {'p99/TII':>8s} {'p99-obs':>10s}")
    print(header)
    for loop in (result.longitudinal, result.lateral):
        ratio = loop.p99_over_table_ii()
        for i, name in enumerate(loop.states):
            st = loop.statistics[name]
            print(f"{loop.loop:13s} {name:6s} {st.unit:6s} {st.p50:10.3g} {st.p90:10.3g} "
                  f"{st.p99:10.3g} {st.max:10.3g} {st.mean:+11.2e} {loop.table_ii[i]:9.3g} "
                  f"{ratio[i]:8.3f} {st.p99_less_offset:10.3g}")


def _sensing(kind: str, seed: int, dt_s: float):
    """None for the true state, else a factory of the estimated sensing of the plant."""
    if kind == "ideal":
        return None
    from campaigns.sil.sensing import EstimatedSensing

    return lambda plant: EstimatedSensing(plant, seed, dt_s)


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    try:
        settings = ResidualFlightSettings(
            duration_s=args.duration_s, warmup_s=args.warmup_s, turbulence=args.turbulence,
            turbulence_wind_20ft_mps=args.turbulence_w20_mps, wind_mps=args.wind_mps,
            wind_toward_deg=args.wind_toward_deg, heading_deg=args.heading_deg, seed=args.seed,
            mass_scale=args.mass_scale, speed_scale=args.speed_scale,
            inertia_scale=args.inertia_scale, excitation_throttle=args.excitation_throttle,
            excitation_elevator=args.excitation_elevator,
            excitation_aileron=args.excitation_aileron)
    except ValueError as error:
        fail(f"{PROG}: {error}")
    try:
        result = measure_residuals(settings, _sensing(args.sensing, settings.seed,
                                                      settings.dt_s))
    except TrimError as error:
        fail(f"{PROG}: {error}")
    except PlantDivergence as error:
        fail(f"{PROG}: the flight left the envelope: {error}", code=1)
    if args.json:
        print(json.dumps(result.as_dict(), allow_nan=False))
    else:
        _print_table(result)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
