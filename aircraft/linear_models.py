"""Decoupled discrete-time linear models of the MH850 about wings-level trim, as the SMPC
uses them (the paper, SIL section: longitudinal and lateral-directional loops apart).

Longitudinal ``x = [u, alpha, theta, q, h]`` (m/s, rad, rad, rad/s, m), inputs
``[throttle, elevator]`` (fraction, normalized elevon travel); lateral-directional
``x = [v, p, r, phi]`` (m/s, rad/s, rad/s, rad), input ``[aileron]`` (normalized).
All are deviations from the trim (``x_trim``, ``u_trim``):

.. math::

    \\delta x_{k+1} = A\\,\\delta x_k + B\\,\\delta u_k, \\qquad
    A = e^{A_c \\Delta t}, \\quad B = \\int_0^{\\Delta t} e^{A_c s}\\,ds\\,B_c ,

with ``A_c, B_c`` central finite differences of the JSBSim model's derivatives
(:func:`aircraft.trim.evaluate_derivatives`, propeller at equilibrium: quasi-steady thrust)
and a zero-order hold over ``dt_s`` (0.1 s, the SMPC's rate).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
from scipy.linalg import expm

from .model import NOMINAL_AIRSPEED_MPS, NOMINAL_ALTITUDE_M, ModelScales, load_fdm
from .trim import TrimResult, evaluate_derivatives, level_state, trim_wings_level

__all__ = [
    "DiscreteLinearModel",
    "LinearModels",
    "Mode",
    "linearize",
    "zero_order_hold",
    "LONGITUDINAL_STATES",
    "LATERAL_STATES",
    "TABLE_II_LONG",
    "TABLE_II_LAT",
    "TABLE_III_LONG",
    "TABLE_III_LAT",
]

LONGITUDINAL_STATES = ("u", "alpha", "theta", "q", "h")
LONGITUDINAL_STATE_UNITS = ("m/s", "rad", "rad", "rad/s", "m")
LONGITUDINAL_INPUTS = ("throttle", "elevator")
LONGITUDINAL_INPUT_UNITS = ("fraction", "normalized")
LATERAL_STATES = ("v", "p", "r", "phi")
LATERAL_STATE_UNITS = ("m/s", "rad/s", "rad/s", "rad")
LATERAL_INPUTS = ("aileron",)
LATERAL_INPUT_UNITS = ("normalized",)

#: The paper's numbers per state, in the state orders above (their one home: the SMPC's
#: design defaults, the residual measurement and the campaigns' metrics read them here).
#: Table II, the uniform additive noise half-widths, state units.
TABLE_II_LONG = (1.5, 1e-2, 1e-2, 1e-2, 0.1)
TABLE_II_LAT = (1.5, 1e-2, 1e-2, 1e-2)
#: Table III, the box on the deviation from the reference, |x - r| <= box, state units.
TABLE_III_LONG = (2.0, 0.1, 0.1, 0.1, 2.0)
TABLE_III_LAT = (2.0, 0.1, 0.1, 0.1)

# central-difference half steps, in each variable's unit
_LONG_STEPS = np.array([0.05, 0.002, 0.002, 0.005, 0.5])
_LONG_INPUT_STEPS = np.array([0.01, 0.005])
_LAT_STEPS = np.array([0.05, 0.005, 0.005, 0.005])
_LAT_INPUT_STEPS = np.array([0.005])


@dataclass(frozen=True)
class Mode:
    """A continuous-time eigenvalue with its natural frequency, damping and period."""

    eigenvalue: complex
    natural_frequency_radps: float
    damping_ratio: float
    period_s: float
    time_constant_s: float


@dataclass(frozen=True)
class DiscreteLinearModel:
    """``dx+ = A dx + B du`` at ``dt_s``, with names and units attached."""

    A: np.ndarray
    B: np.ndarray
    dt_s: float
    states: tuple[str, ...]
    state_units: tuple[str, ...]
    inputs: tuple[str, ...]
    input_units: tuple[str, ...]
    x_trim: np.ndarray
    u_trim: np.ndarray
    A_continuous: np.ndarray
    B_continuous: np.ndarray

    def modes(self) -> list[Mode]:
        """Continuous-time modes, one per eigenvalue with non-negative imaginary part."""
        out = []
        for lam in np.linalg.eigvals(self.A_continuous):
            if lam.imag < -1e-12:
                continue
            wn = abs(lam)
            zeta = -lam.real / wn if wn > 0 else 1.0
            out.append(Mode(
                eigenvalue=complex(lam),
                natural_frequency_radps=float(wn),
                damping_ratio=float(zeta),
                period_s=float(2 * math.pi / lam.imag) if lam.imag > 1e-12 else math.inf,
                time_constant_s=float(-1.0 / lam.real) if abs(lam.real) > 1e-12 else math.inf,
            ))
        return sorted(out, key=lambda m: m.natural_frequency_radps)

    def as_dict(self) -> dict:
        return {
            "A": self.A.tolist(), "B": self.B.tolist(), "dt_s": self.dt_s,
            "states": list(self.states), "state_units": list(self.state_units),
            "inputs": list(self.inputs), "input_units": list(self.input_units),
            "x_trim": self.x_trim.tolist(), "u_trim": self.u_trim.tolist(),
        }


@dataclass(frozen=True)
class LinearModels:
    """Both loops at one point of the uncertainty box, and the trim they are about."""

    longitudinal: DiscreteLinearModel
    lateral: DiscreteLinearModel
    trim: TrimResult
    mass_scale: float
    speed_scale: float
    inertia_scale: float


def _jacobian(f, x0: np.ndarray, steps: np.ndarray) -> np.ndarray:
    columns = []
    for i, h in enumerate(steps):
        dx = np.zeros_like(x0)
        dx[i] = h
        columns.append((f(x0 + dx) - f(x0 - dx)) / (2.0 * h))
    return np.column_stack(columns)


def zero_order_hold(a: np.ndarray, b: np.ndarray, dt_s: float) -> tuple[np.ndarray, np.ndarray]:
    """Zero-order hold: ``expm([[A, B], [0, 0]] dt)``."""
    n, m = b.shape
    block = np.zeros((n + m, n + m))
    block[:n, :n] = a
    block[:n, n:] = b
    phi = expm(block * dt_s)
    return phi[:n, :n], phi[:n, n:]


def _frozen(array: np.ndarray) -> np.ndarray:
    array = np.array(array, dtype=float)
    array.setflags(write=False)
    return array


@functools.lru_cache(maxsize=256)
def linearize(mass_scale: float = 1.0, speed_scale: float = 1.0, inertia_scale: float = 1.0,
              dt_s: float = 0.1, airspeed_mps: float = NOMINAL_AIRSPEED_MPS,
              altitude_m: float = NOMINAL_ALTITUDE_M) -> LinearModels:
    """Trim at ``airspeed_mps * speed_scale`` and ``altitude_m``, then linearize both loops.

    Parameters
    ----------
    mass_scale, speed_scale, inertia_scale : float
        The uncertain parameters q of the paper, as factors on the nominal values.
    dt_s : float
        Sample time of the discrete models [s].
    """
    if not (dt_s > 0.0 and math.isfinite(dt_s)):
        raise ValueError(f"dt_s must be positive, got {dt_s!r}")
    if not 0.0 < speed_scale <= 3.0:
        raise ValueError(f"speed_scale must be in (0, 3], got {speed_scale!r}")
    fdm = load_fdm(ModelScales(mass_scale, inertia_scale))
    airspeed = airspeed_mps * speed_scale
    trim = trim_wings_level(fdm, airspeed, altitude_m)
    x_rb = level_state(airspeed, altitude_m, trim.alpha_rad)
    u_rb = np.array([trim.throttle, trim.elevator, 0.0])

    def longitudinal(z: np.ndarray) -> np.ndarray:
        u, alpha, theta, q, h = z[:5]
        throttle, elevator = z[5:]
        x = x_rb.copy()
        x[0], x[2], x[4], x[7], x[8] = u, u * math.tan(alpha), q, theta, h
        d = evaluate_derivatives(fdm, x, np.array([throttle, elevator, 0.0]))
        w = x[2]
        alpha_dot = (u * d[2] - w * d[0]) / (u * u + w * w)
        return np.array([d[0], alpha_dot, d[7], d[4], d[8]])

    def lateral(z: np.ndarray) -> np.ndarray:
        v, p, r, phi, aileron = z
        x = x_rb.copy()
        x[1], x[3], x[5], x[6] = v, p, r, phi
        d = evaluate_derivatives(fdm, x, np.array([trim.throttle, trim.elevator, aileron]))
        return np.array([d[1], d[3], d[5], d[6]])

    x_long = np.array([x_rb[0], trim.alpha_rad, trim.theta_rad, 0.0, altitude_m])
    z_long = np.concatenate([x_long, u_rb[:2]])
    j_long = _jacobian(longitudinal, z_long, np.concatenate([_LONG_STEPS, _LONG_INPUT_STEPS]))
    z_lat = np.array([0.0, 0.0, 0.0, 0.0, 0.0])
    j_lat = _jacobian(lateral, z_lat, np.concatenate([_LAT_STEPS, _LAT_INPUT_STEPS]))

    def model(jac, n, states, state_units, inputs, input_units, x_trim, u_trim):
        a_c, b_c = jac[:, :n], jac[:, n:]
        a_d, b_d = zero_order_hold(a_c, b_c, dt_s)
        return DiscreteLinearModel(
            A=_frozen(a_d), B=_frozen(b_d), dt_s=dt_s, states=states,
            state_units=state_units, inputs=inputs, input_units=input_units,
            x_trim=_frozen(x_trim), u_trim=_frozen(u_trim),
            A_continuous=_frozen(a_c), B_continuous=_frozen(b_c))

    return LinearModels(
        longitudinal=model(j_long, 5, LONGITUDINAL_STATES, LONGITUDINAL_STATE_UNITS,
                           LONGITUDINAL_INPUTS, LONGITUDINAL_INPUT_UNITS, x_long, u_rb[:2]),
        lateral=model(j_lat, 4, LATERAL_STATES, LATERAL_STATE_UNITS, LATERAL_INPUTS,
                      LATERAL_INPUT_UNITS, np.zeros(4), np.zeros(1)),
        trim=trim,
        mass_scale=mass_scale,
        speed_scale=speed_scale,
        inertia_scale=inertia_scale,
    )
