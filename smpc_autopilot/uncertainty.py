"""Parametric uncertainty q = (mass, speed, inertia) scales and the models A(q), B(q).

The uncertain parameter is normalized, ``s = (scale - 1) / f`` in ``[-1, 1]^3`` with
f = ``uncertainty_fraction`` (0.3), and drawn uniformly and independently per coordinate.
A(q), B(q) are **trilinear interpolants** of the aircraft's linearization on a
``g x g x g`` grid of the box (g = 3: the 8 corners, the 12 edge midpoints, the 6 face
centres and the centre):

    A(s) = sum_g lambda_g(s) A_g,   lambda_g(s) = prod_k phi_{g_k}(s_k) >= 0,  sum_g lambda_g = 1,

with phi the 1-D hat functions. Because the weights are non-negative and sum to one, every
A(s), B(s) lies in the convex hull of the grid models: a property that holds at every grid
model (a Lyapunov decrease, a one-step robust constraint) holds on the whole box. The grid
models are the "vertices" of the design. How well the interpolant matches the aircraft at
other points is measured by :func:`interpolation_error` at held-out random points.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

__all__ = ["UncertainModel", "hat_weights", "gram_1d", "build_uncertain_models",
           "interpolation_error"]


def _nodes(g: int) -> np.ndarray:
    return np.linspace(-1.0, 1.0, g)


def hat_weights_1d(s: np.ndarray, g: int) -> np.ndarray:
    """Hat-function weights, shape (len(s), g), of points s in [-1, 1] on g uniform nodes."""
    nodes = _nodes(g)
    h = nodes[1] - nodes[0]
    return np.clip(1.0 - np.abs(s[:, None] - nodes[None, :]) / h, 0.0, None)


def hat_weights(s: np.ndarray, g: int) -> np.ndarray:
    """Trilinear weights lambda(s), shape (N, g**3), grid index ``(i_mass, i_speed, i_inertia)``
    in C order."""
    s = np.atleast_2d(np.asarray(s, dtype=float))
    w0, w1, w2 = (hat_weights_1d(s[:, k], g) for k in range(3))
    return (w0[:, :, None, None] * w1[:, None, :, None] * w2[:, None, None, :]).reshape(len(s), -1)


def gram_1d(g: int) -> np.ndarray:
    """E[phi_i(s) phi_j(s)] for s ~ U(-1, 1), closed form for hat functions on g nodes.

    Each interior node: 2h/3 * 1/2 on the diagonal, boundary nodes h/3 * 1/2, neighbours
    h/6 * 1/2 (the density of U(-1, 1) is 1/2).
    """
    h = 2.0 / (g - 1)
    m = np.zeros((g, g))
    for i in range(g):
        m[i, i] = (2.0 * h / 3.0 if 0 < i < g - 1 else h / 3.0) * 0.5
        if i + 1 < g:
            m[i, i + 1] = m[i + 1, i] = h / 6.0 * 0.5
    return m


@dataclass(frozen=True)
class UncertainModel:
    """One loop's uncertain discrete model (deviation coordinates about the nominal trim).

    Attributes
    ----------
    name : str
        ``"longitudinal"`` or ``"lateral"``.
    A_grid, B_grid : ndarray, shape (G, n, n), (G, n, m)
        Models at the grid points (G = g**3).
    grid_scales : ndarray, shape (G, 3)
        (mass, speed, inertia) scale of each grid point.
    g : int
        Grid points per axis.
    fraction : float
        Half-width f of the scale box.
    states, inputs, state_units, input_units : tuple of str
    x_trim, u_trim : ndarray
        Nominal (centre) trim state and input, absolute, SI.
    dt_s : float
    """

    name: str
    A_grid: np.ndarray
    B_grid: np.ndarray
    grid_scales: np.ndarray
    g: int
    fraction: float
    states: tuple
    inputs: tuple
    state_units: tuple
    input_units: tuple
    x_trim: np.ndarray
    u_trim: np.ndarray
    dt_s: float

    @property
    def n(self) -> int:
        return self.A_grid.shape[1]

    @property
    def m(self) -> int:
        return self.B_grid.shape[2]

    @property
    def A_nominal(self) -> np.ndarray:
        return self.matrices(np.zeros((1, 3)))[0][0]

    @property
    def B_nominal(self) -> np.ndarray:
        return self.matrices(np.zeros((1, 3)))[1][0]

    def weights(self, s: np.ndarray) -> np.ndarray:
        return hat_weights(s, self.g)

    def matrices(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """A(s), B(s) for normalized parameters s, shape (N, 3) -> (N, n, n), (N, n, m)."""
        lam = self.weights(s)
        G = self.A_grid.shape[0]
        A = (lam @ self.A_grid.reshape(G, -1)).reshape(-1, self.n, self.n)
        B = (lam @ self.B_grid.reshape(G, -1)).reshape(-1, self.n, self.m)
        return A, B

    def gram(self) -> np.ndarray:
        """E[lambda lambda'] (G x G) for s uniform on the box: the Kronecker cube of the 1-D gram."""
        m1 = gram_1d(self.g)
        return np.kron(np.kron(m1, m1), m1)

    def mean_weights(self) -> np.ndarray:
        """E[lambda] (G,)."""
        return self.gram().sum(axis=1)


def grid_scales(g: int, fraction: float) -> np.ndarray:
    nodes = _nodes(g)
    return np.array([(1.0 + fraction * a, 1.0 + fraction * b, 1.0 + fraction * c)
                     for a, b, c in itertools.product(nodes, nodes, nodes)])


def build_uncertain_models(models_provider, fraction: float, g: int, dt_s: float
                           ) -> tuple[UncertainModel, UncertainModel]:
    """Linearize at every grid point and return the (longitudinal, lateral) uncertain models.

    ``models_provider(mass_scale=, speed_scale=, inertia_scale=, dt_s=)`` returns an object
    with ``.longitudinal`` and ``.lateral`` discrete models (``A``, ``B``, names, trims).
    """
    scales = grid_scales(g, fraction)
    longs, lats = [], []
    for ms, vs, js in scales:
        lm = models_provider(mass_scale=float(ms), speed_scale=float(vs),
                             inertia_scale=float(js), dt_s=dt_s)
        longs.append(lm.longitudinal)
        lats.append(lm.lateral)
    centre = len(scales) // 2 if g % 2 == 1 else None
    if centre is None:
        # even grid: nominal trim comes from an extra call at the centre
        nominal = models_provider(mass_scale=1.0, speed_scale=1.0, inertia_scale=1.0, dt_s=dt_s)
        nom = (nominal.longitudinal, nominal.lateral)
    else:
        nom = (longs[centre], lats[centre])
    out = []
    for name, seq, c in (("longitudinal", longs, nom[0]), ("lateral", lats, nom[1])):
        out.append(UncertainModel(
            name=name,
            A_grid=np.array([np.asarray(d.A, float) for d in seq]),
            B_grid=np.array([np.asarray(d.B, float) for d in seq]),
            grid_scales=scales, g=g, fraction=fraction,
            states=tuple(c.states), inputs=tuple(c.inputs),
            state_units=tuple(c.state_units), input_units=tuple(c.input_units),
            x_trim=np.asarray(c.x_trim, float).copy(), u_trim=np.asarray(c.u_trim, float).copy(),
            dt_s=float(c.dt_s),
        ))
    return out[0], out[1]


def interpolation_error(models_provider, models: tuple[UncertainModel, UncertainModel],
                        points: int, rng: np.random.Generator) -> dict:
    """Relative error of the interpolant at held-out random points of the box.

    Returns ``{"longitudinal": {"A": max_rel, "B": max_rel}, "lateral": {...}, "points": k}``
    with ``max_rel = max_points ||A_interp - A_true||_F / ||A_true - I||_F`` (the identity of a
    discrete model would hide the error) and ``||B_interp - B_true||_F / ||B_true||_F``.
    """
    if points <= 0:
        return {"points": 0}
    fraction = models[0].fraction
    s = rng.uniform(-1.0, 1.0, size=(points, 3))
    res = {"points": int(points)}
    errs = {mdl.name: {"A": 0.0, "B": 0.0} for mdl in models}
    for sk in s:
        sc = 1.0 + fraction * sk
        lm = models_provider(mass_scale=float(sc[0]), speed_scale=float(sc[1]),
                             inertia_scale=float(sc[2]), dt_s=models[0].dt_s)
        for mdl, true in ((models[0], lm.longitudinal), (models[1], lm.lateral)):
            A, B = mdl.matrices(sk[None, :])
            ea = np.linalg.norm(A[0] - true.A) / np.linalg.norm(true.A - np.eye(mdl.n))
            eb = np.linalg.norm(B[0] - true.B) / max(np.linalg.norm(true.B), 1e-300)
            errs[mdl.name]["A"] = max(errs[mdl.name]["A"], float(ea))
            errs[mdl.name]["B"] = max(errs[mdl.name]["B"], float(eb))
    res.update(errs)
    return res
