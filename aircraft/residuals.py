"""One-step residuals of the 0.1 s linear models against the JSBSim plant: a measured noise box.

The SMPC's deviation model is ``dx+ = A dx + B du + w`` with ``w`` in a box W.  Here the
plant itself says how large ``w`` is: the aircraft flies wings-level and straight at its
trim (in Dryden turbulence and a steady wind, as the campaigns fly), held near trim by a
discrete LQR on the deviations plus a small seeded random excitation of the inputs, and at
every sample ``k`` (``dt_s``, 0.1 s)

.. math::

    w_k = \\delta x_{k+1} - A\\,\\delta x_k - B\\,\\delta u_k, \\qquad
    \\delta x = x - x_{trim}, \\quad \\delta u = u - u_{trim},

with ``A, B`` the linear models of the same aircraft (:func:`aircraft.linear_models.linearize`
at the flight's mass, speed and inertia scales) and ``du`` the command actually applied (after
the throttle's 0..1 clip and the surfaces' +-0.2).  The residual holds everything the model
leaves out: the gusts' change over one step, the nonlinearity over the flown excursion, the
propeller's lag (the model's thrust is quasi-steady) and JSBSim's frame order (an input acts
one 0.01 s frame late, so about a tenth of ``B du_k`` arrives a step later).  Per state the
result gives the 50th, 90th and 99th percentiles and the maximum of ``|w|``, the mean of
``|w|``, and the mean and standard deviation of ``w``.

The feedback only keeps the aircraft near trim (the bare airframe has a lightly damped
phugoid and a slow spiral); the residual of a step does not depend on it except through the
state and command it visits.

Configure, then fly::

    result = measure_residuals(ResidualFlightSettings(duration_s=600.0, seed=1))
    result.longitudinal.statistics["u"].p99
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

import numpy as np
from scipy.linalg import solve_discrete_are

from .linear_models import TABLE_II_LAT, TABLE_II_LONG, DiscreteLinearModel, linearize
from .model import NOMINAL_AIRSPEED_MPS, NOMINAL_ALTITUDE_M
from .model import ModelScales
from .plant import Command, Plant, PlantSettings
from .trim import TrimResult
from .wind import TURBULENCE_TYPES, WindSettings

__all__ = [
    "LoopResiduals",
    "ResidualFlightSettings",
    "ResidualMeasurement",
    "ResidualStatistics",
    "TABLE_II_LAT",
    "TABLE_II_LONG",
    "holding_gain",
    "less_observed_offset",
    "measure_residuals",
]

#: Largest deviations the holding LQR is weighted to accept (Bryson's rule, Q = diag(1/d^2)):
#: longitudinal [u, alpha, theta, q, h], lateral [v, p, r, phi], state units.
HOLD_DEVIATION_LONG = (1.0, 0.05, 0.05, 0.2, 1.0)
HOLD_DEVIATION_LAT = (1.0, 0.2, 0.2, 0.05)
#: Largest input deviations of the holding LQR (R = diag(1/d^2)): [throttle, elevator], [aileron].
HOLD_INPUT_LONG = (0.2, 0.05)
HOLD_INPUT_LAT = (0.05,)
#: The FCS's saturation of the elevator and aileron commands (``MH850_fcs.xml``, +-0.2).
_SURFACE_LIMIT = 0.2



@dataclass(frozen=True)
class ResidualFlightSettings:
    """One residual-measurement flight.

    Attributes
    ----------
    duration_s : float
        Flight time after the warm-up [s]; ``duration_s / dt_s`` residuals per state.
    warmup_s : float
        Flown first and not counted [s] (the Dryden filters start from rest).
    dt_s : float
        Sample time of the linear models and of the command hold [s] (the SMPC's 0.1).
    turbulence : str
        ``"milspec"``, ``"tustin"`` or ``"none"`` (JSBSim's Dryden forms).
    turbulence_wind_20ft_mps : float
        Dryden intensity parameter W20 [m/s] (the campaigns: 1.0); 0 is calm air.
    turbulence_severity : int
        Milspec probability-of-exceedance index (1..7), high-altitude model only.
    wind_mps : float
        Steady wind speed [m/s] (the campaigns draw it in [-1, 1]).
    wind_toward_deg : float
        Where the steady wind blows toward, degrees clockwise from north.
    heading_deg : float
        Heading of the straight flight, degrees clockwise from north.  JSBSim orients the
        Dryden axes by the steady wind's azimuth (north when there is no wind), the gust
        roll and pitch rates included: flown along the wind the roll-rate gust acts in
        roll, flown across it in pitch.  The residual's shape depends on the heading
        relative to the wind (the default flies across it).
    altitude_m : float
        Trim altitude above sea level [m].
    mass_scale, speed_scale, inertia_scale : float
        The aircraft's factors on nominal mass, trim airspeed and inertia; the linear models
        are those of the same aircraft.
    excitation_throttle, excitation_elevator, excitation_aileron : float
        Half-widths of the uniform random input excitation added to the feedback command and
        held for one sample (throttle fraction; normalized elevon travel).
    seed : int
        Seeds the turbulence and the excitation (``SeedSequence(seed).spawn(2)``).
    """

    duration_s: float = 300.0
    warmup_s: float = 5.0
    dt_s: float = 0.1
    turbulence: str = "milspec"
    turbulence_wind_20ft_mps: float = 1.0
    turbulence_severity: int = 3
    wind_mps: float = 1.0
    wind_toward_deg: float = 90.0
    heading_deg: float = 0.0
    altitude_m: float = NOMINAL_ALTITUDE_M
    mass_scale: float = 1.0
    speed_scale: float = 1.0
    inertia_scale: float = 1.0
    excitation_throttle: float = 0.02
    excitation_elevator: float = 0.005
    excitation_aileron: float = 0.005
    seed: int = 0

    def __post_init__(self) -> None:
        if not (self.dt_s > 0.0 and math.isfinite(self.dt_s)):
            raise ValueError(f"dt_s must be positive, got {self.dt_s!r}")
        if not (math.isfinite(self.duration_s) and self.duration_s >= 10 * self.dt_s):
            raise ValueError(f"duration_s must be at least 10 samples, got {self.duration_s!r}")
        if not (0.0 <= self.warmup_s <= 600.0):
            raise ValueError(f"warmup_s must be in [0, 600], got {self.warmup_s!r}")
        if self.turbulence not in TURBULENCE_TYPES:
            raise ValueError(f"turbulence must be one of {tuple(TURBULENCE_TYPES)}")
        if not 0.0 <= self.wind_mps <= 30.0:
            raise ValueError(f"wind_mps must be in [0, 30], got {self.wind_mps!r}")
        if not 0.0 < self.speed_scale <= 3.0:
            raise ValueError(f"speed_scale must be in (0, 3], got {self.speed_scale!r}")
        ModelScales(self.mass_scale, self.inertia_scale)  # validates the scales
        for name in ("excitation_throttle", "excitation_elevator", "excitation_aileron"):
            if not 0.0 <= getattr(self, name) <= 0.1:
                raise ValueError(f"{name} must be in [0, 0.1], got {getattr(self, name)!r}")
        if not (isinstance(self.seed, int) and self.seed >= 0):
            raise ValueError(f"seed must be a non-negative integer, got {self.seed!r}")
        self.wind_settings(0)  # the wind's own checks (W20, severity) with a valid seed

    @property
    def airspeed_mps(self) -> float:
        return NOMINAL_AIRSPEED_MPS * self.speed_scale

    def wind_settings(self, turbulence_seed: int) -> WindSettings:
        return WindSettings(
            toward_deg=self.wind_toward_deg, intensity_mps=self.wind_mps,
            turbulence=self.turbulence, turbulence_wind_20ft_mps=self.turbulence_wind_20ft_mps,
            turbulence_severity=self.turbulence_severity, turbulence_seed=turbulence_seed)


@dataclass(frozen=True)
class ResidualStatistics:
    """One state's residual over a flight, in the state's unit.

    Percentiles, maximum and mean of ``|w|``; mean (the bias) and standard deviation of
    ``w``; the largest deviation from trim the flight visited; the lag-one autocorrelation
    of ``w`` (0 for white noise: the design's W assumes independent steps, turbulence is
    not); ``p99_less_offset``, the 99th percentile of ``|w_k - hat d_{k-1}|``, what is left
    of the residual once the autopilot's disturbance observer has taken its slow part
    (:func:`less_observed_offset`).
    """

    state: str
    unit: str
    p50: float
    p90: float
    p99: float
    max: float
    mean_abs: float
    mean: float
    std: float
    max_abs_deviation: float
    lag1_autocorrelation: float
    p99_less_offset: float

    def as_dict(self) -> dict:
        return asdict(self)


#: The time constant of the autopilot's disturbance observer, s
#: (``smpc_autopilot.autopilot.OBSERVER_TIME_CONSTANT_S``; a test keeps them equal).
OBSERVER_TIME_CONSTANT_S = 2.0


def less_observed_offset(w: np.ndarray, dt_s: float,
                         time_constant_s: float = OBSERVER_TIME_CONSTANT_S) -> np.ndarray:
    """The residuals less the disturbance observer's estimate before each step,

    .. math::

        e_k = w_k - \\hat d_{k-1}, \\qquad
        \\hat d_k = \\hat d_{k-1} + \\lambda (w_k - \\hat d_{k-1}), \\quad
        \\lambda = 1 - e^{-dt / \\tau}, \\quad \\hat d_{-1} = 0:

    the autopilot predicts with ``A x + B u + hat d`` (:mod:`smpc_autopilot.offset_free`),
    so ``e`` is the error its prediction makes, the noise its design must hold."""
    lam = 1.0 - math.exp(-dt_s / time_constant_s)
    out = np.empty_like(w)
    d = np.zeros(w.shape[1])
    for k, row in enumerate(w):
        out[k] = row - d
        d = d + lam * (row - d)
    return out


@dataclass(frozen=True)
class LoopResiduals:
    """One loop's record over the counted samples and its statistics by state name.

    ``state_deviation`` is ``dx_k`` for ``k = 0..n`` (``n + 1`` rows), ``input_deviation``
    the applied ``du_k`` (``n`` rows) and ``residuals`` ``w_k`` (``n`` rows), so that
    ``w_k = dx_{k+1} - A dx_k - B du_k`` with ``A, B`` of ``model``.
    """

    loop: str
    states: tuple[str, ...]
    units: tuple[str, ...]
    residuals: np.ndarray
    state_deviation: np.ndarray
    input_deviation: np.ndarray
    model: DiscreteLinearModel = field(repr=False)
    statistics: dict[str, ResidualStatistics] = field(repr=False)

    def p99(self) -> np.ndarray:
        """Return the 99th percentiles of ``|w|`` in state order (a candidate W half-width)."""
        return np.array([self.statistics[s].p99 for s in self.states])

    @property
    def table_ii(self) -> tuple[float, ...]:
        """The paper's Table II half-widths of this loop, in state order."""
        return TABLE_II_LONG if self.loop == "longitudinal" else TABLE_II_LAT

    def p99_over_table_ii(self) -> np.ndarray:
        """``p99 / d`` per state, ``d`` the paper's Table II half-width."""
        return self.p99() / np.array(self.table_ii)

    def as_dict(self) -> dict:
        """Per state its statistics, Table II's half-width and the p99 over it."""
        ratio = self.p99_over_table_ii()
        return {s: {**self.statistics[s].as_dict(), "table_ii": d,
                    "p99_over_table_ii": float(ratio[i])}
                for i, (s, d) in enumerate(zip(self.states, self.table_ii, strict=True))}


@dataclass(frozen=True)
class ResidualMeasurement:
    """The result of :func:`measure_residuals`: both loops, the settings and seeds used.

    ``saturated_samples`` counts the counted samples whose command hit a limit (throttle
    0..1, surfaces +-0.2); ``du`` is the clipped command there, but a saturated flight is
    not the near-trim flight the box is meant for.
    """

    settings: ResidualFlightSettings
    turbulence_seed: int
    samples: int
    saturated_samples: int
    longitudinal: LoopResiduals
    lateral: LoopResiduals
    trim: TrimResult
    gains: dict[str, np.ndarray] = field(repr=False)
    #: whose residuals: ``ideal`` (the true state) or ``estimated`` (the estimate's)
    sensing: str = "ideal"

    def as_dict(self) -> dict:
        return {
            "settings": asdict(self.settings),
            "turbulence_seed": self.turbulence_seed,
            "samples": self.samples,
            "saturated_samples": self.saturated_samples,
            "sensing": self.sensing,
            "longitudinal": self.longitudinal.as_dict(),
            "lateral": self.lateral.as_dict(),
            "trim": self.trim.as_dict(),
            "holding_gain": {loop: k.tolist() for loop, k in self.gains.items()},
        }


def holding_gain(model: DiscreteLinearModel, max_deviation: tuple[float, ...],
                 max_input: tuple[float, ...]) -> np.ndarray:
    """Discrete LQR gain ``K`` (``du = K dx``) with Bryson weights.

    ``Q = diag(1/d_x^2)``, ``R = diag(1/d_u^2)`` from the largest acceptable deviations;
    ``K = -(R + B'PB)^-1 B'PA`` with ``P`` the solution of the discrete Riccati equation.
    """
    a, b = model.A, model.B
    q = np.diag(1.0 / np.square(max_deviation))
    r = np.diag(1.0 / np.square(max_input))
    p = solve_discrete_are(a, b, q, r)
    return -np.linalg.solve(r + b.T @ p @ b, b.T @ p @ a)


def _frozen(array: np.ndarray) -> np.ndarray:
    array = np.array(array, dtype=float)
    array.setflags(write=False)
    return array


def _loop_residuals(name: str, loop: DiscreteLinearModel, dx: np.ndarray,
                    du: np.ndarray, dt_s: float) -> LoopResiduals:
    """``dx`` has one row more than ``du``: the state after the last command."""
    w = dx[1:] - dx[:-1] @ loop.A.T - du @ loop.B.T
    p99_less = np.percentile(np.abs(less_observed_offset(w, dt_s)), 99.0, axis=0)
    magnitude = np.abs(w)
    centred = w - w.mean(axis=0)
    power = np.sum(centred * centred, axis=0)
    lag1 = np.divide(np.sum(centred[1:] * centred[:-1], axis=0), power,
                     out=np.zeros(w.shape[1]), where=power > 0.0)
    p50, p90, p99 = np.percentile(magnitude, [50.0, 90.0, 99.0], axis=0)
    stats = {
        s: ResidualStatistics(
            state=s, unit=unit, p50=float(p50[i]), p90=float(p90[i]), p99=float(p99[i]),
            max=float(magnitude[:, i].max()), mean_abs=float(magnitude[:, i].mean()),
            mean=float(w[:, i].mean()),
            std=float(w[:, i].std()), max_abs_deviation=float(np.abs(dx[:, i]).max()),
            lag1_autocorrelation=float(lag1[i]), p99_less_offset=float(p99_less[i]))
        for i, (s, unit) in enumerate(zip(loop.states, loop.state_units, strict=True))}
    return LoopResiduals(name, loop.states, loop.state_units, _frozen(w), _frozen(dx),
                         _frozen(du), loop, stats)


def measure_residuals(settings: ResidualFlightSettings = ResidualFlightSettings(),
                      sensing=None) -> ResidualMeasurement:
    """Fly ``settings`` and return the one-step residuals of both loops (module docstring).

    ``sensing``, if given, is called with the plant at its start and returns what the
    autopilot reads: an object with ``update(plant, state)`` after each sample and
    ``estimate()`` (:class:`campaigns.sil.sensing.EstimatedSensing`). The holding feedback
    then acts on the estimate, and the residuals are the estimate's, ``hat x_{k+1} - A hat
    x_k - B du_k``: the noise a design flown on that estimate must hold.

    Raises
    ------
    aircraft.plant.PlantDivergence
        If the flight leaves the envelope (it should not near trim).
    aircraft.trim.TrimError
        If the scaled aircraft has no wings-level trim.

    """
    turbulence_sequence, excitation_sequence = np.random.SeedSequence(settings.seed).spawn(2)
    turbulence_seed = int(turbulence_sequence.generate_state(1)[0] % 2**31)
    rng = np.random.default_rng(excitation_sequence)

    models = linearize(settings.mass_scale, settings.speed_scale, settings.inertia_scale,
                       settings.dt_s, NOMINAL_AIRSPEED_MPS, settings.altitude_m)
    lon, lat = models.longitudinal, models.lateral
    k_lon = holding_gain(lon, HOLD_DEVIATION_LONG, HOLD_INPUT_LONG)
    k_lat = holding_gain(lat, HOLD_DEVIATION_LAT, HOLD_INPUT_LAT)

    plant = Plant(PlantSettings(
        altitude_m=settings.altitude_m, airspeed_mps=settings.airspeed_mps,
        heading_deg=settings.heading_deg, mass_scale=settings.mass_scale,
        inertia_scale=settings.inertia_scale, wind=settings.wind_settings(turbulence_seed)))
    steps_per_sample = round(settings.dt_s / plant.dt_s)
    if not math.isclose(steps_per_sample * plant.dt_s, settings.dt_s, rel_tol=1e-9):
        raise ValueError(f"dt_s must be a multiple of the plant's {plant.dt_s} s")

    warmup = round(settings.warmup_s / settings.dt_s)
    n = round(settings.duration_s / settings.dt_s)
    total = warmup + n
    # excitation drawn in one block: the numbers do not depend on the flight's branches
    half_widths = np.array([settings.excitation_throttle, settings.excitation_elevator,
                            settings.excitation_aileron])
    excitation = rng.uniform(-1.0, 1.0, size=(total, 3)) * half_widths

    dx_lon = np.empty((total + 1, 5))
    dx_lat = np.empty((total + 1, 4))
    du_lon = np.empty((total, 2))
    du_lat = np.empty((total, 1))
    reader = sensing(plant) if sensing is not None else None
    state = plant.state if reader is None else reader.estimate()
    dx_lon[0], dx_lat[0] = state.longitudinal - lon.x_trim, state.lateral - lat.x_trim
    saturated = np.zeros(total, dtype=bool)
    for k in range(total):
        wanted_lon = lon.u_trim + k_lon @ dx_lon[k] + excitation[k, :2]
        wanted_lat = lat.u_trim + k_lat @ dx_lat[k] + excitation[k, 2:]
        # what the plant applies: throttle clipped to 0..1, surfaces saturated by the FCS
        u_lon = np.clip(wanted_lon, (0.0, -_SURFACE_LIMIT), (1.0, _SURFACE_LIMIT))
        u_lat = np.clip(wanted_lat, -_SURFACE_LIMIT, _SURFACE_LIMIT)
        saturated[k] = np.any(u_lon != wanted_lon) or np.any(u_lat != wanted_lat)
        du_lon[k], du_lat[k] = u_lon - lon.u_trim, u_lat - lat.u_trim
        plant.run(Command(throttle=u_lon[0], elevator=u_lon[1], aileron=u_lat[0]),
                  steps_per_sample)
        state = plant.state
        if reader is not None:
            reader.update(plant, state)
            state = reader.estimate()
        dx_lon[k + 1] = state.longitudinal - lon.x_trim
        dx_lat[k + 1] = state.lateral - lat.x_trim

    return ResidualMeasurement(
        settings=settings, turbulence_seed=turbulence_seed, samples=n,
        saturated_samples=int(saturated[warmup:].sum()),
        longitudinal=_loop_residuals("longitudinal", lon, dx_lon[warmup:], du_lon[warmup:],
                                     settings.dt_s),
        lateral=_loop_residuals("lateral", lat, dx_lat[warmup:], du_lat[warmup:],
                                settings.dt_s),
        trim=models.trim, gains={"longitudinal": k_lon, "lateral": k_lat},
        sensing="ideal" if sensing is None else "estimated")
