"""The records of the offline design: one loop's (:class:`LoopDesign`), both loops'
(:class:`SMPCDesign`) and what each design step reports (:class:`LoopDesignInfo`,
:class:`DesignInfo`).

The two ``info`` records are frozen dataclasses read by attribute; they are also read-only
mappings of their field names (``loop.info["noise_halfwidth_used"]``,
``design.info.get("interpolation_error")``), the form the checks, scripts and the code
generator read and the one a test's stand-in loop gives as a plain dict. ``to_dict`` /
``from_dict`` are their JSON form in the design cache (:mod:`smpc_autopilot.design_cache`).
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from dataclasses import asdict, dataclass, fields
from pathlib import Path
from typing import Any

import numpy as np

from .settings import SMPCSettings
from .trim_schedule import TrimSchedule

__all__ = ["LoopDesignInfo", "DesignInfo", "LoopDesign", "SMPCDesign"]


class _FieldMapping(Mapping):
    """A dataclass read as a mapping of its field names (read-only: the record is frozen)."""

    def __getitem__(self, key: str) -> Any:
        if key not in self._field_names():
            raise KeyError(key)
        return getattr(self, key)

    def __iter__(self) -> Iterator[str]:
        return iter(self._field_names())

    def __len__(self) -> int:
        return len(self._field_names())

    def _field_names(self) -> tuple[str, ...]:
        return tuple(f.name for f in fields(self))

    def to_dict(self) -> dict:
        """The JSON-serializable form (every field)."""
        return asdict(self)

    @classmethod
    def from_dict(cls, data: Mapping):
        """The record of :meth:`to_dict`'s form (an unknown key is an error)."""
        return cls(**data)


@dataclass(frozen=True, eq=True)
class LoopDesignInfo(_FieldMapping):
    """What one loop's design reports (JSON-serializable). The SMPC fills every field; the
    LQMPC (:func:`~smpc_autopilot.lqmpc.lqmpc_loop_design`) only the first eight, the others
    are None.

    Attributes
    ----------
    samples_per_constraint : int
        Ntilde (1 for the LQMPC).
    constraints_sampled, constraints_after_reduction : int
        Rows before any reduction and in the online QP.
    design_time_s : float
    feasible_at_trim : bool
        The hard QP is feasible at dx = 0.
    reduction_method : str
        ``"compress"``, ``"exact"`` or ``"none"`` (LQMPC).
    counts_by_kind : dict
        ``{kind: {"before": rows, "after": rows}}``.
    row_kinds : list of str
        Each online row's kind, in row order.
    samples_from_bound : bool
        Ntilde is the bound's (no ``sample_count_override``).
    zeta : int
        T m, the decisions the sample bound is taken for.
    compress_cells : int
    empty_groups : int
        Groups whose reduction found an empty set (kept whole).
    feasible_share_quarter_box : float
        Share of deviations in a quarter of the state box at which the QP is feasible.
    time_gain_cost_s, time_sampling_reduction_s : float
    lmi_gamma : float
    lmi_status : str
    noise_halfwidth_used : list of float
        The half-width of the uniform noise the rows were tightened for.
    rows_before_final_reduction : int
    first_step_set_scale : float
        Scale c of the first-step set C = {|dx| <= c box}.
    recursive_feasibility_certified : bool
    P_minus_P_expected_min_eig : float
    input_blocks : list of int
        The move blocking of v (:mod:`smpc_autopilot.blocking`); None: unblocked.
    rows_before_blocking_reduction : int
        Rows of the blocked QP before the rows redundant in the blocked space were removed.
    """

    samples_per_constraint: int
    constraints_sampled: int
    constraints_after_reduction: int
    design_time_s: float
    feasible_at_trim: bool
    reduction_method: str
    counts_by_kind: dict
    row_kinds: list
    samples_from_bound: bool | None = None
    zeta: int | None = None
    compress_cells: int | None = None
    empty_groups: int | None = None
    feasible_share_quarter_box: float | None = None
    time_gain_cost_s: float | None = None
    time_sampling_reduction_s: float | None = None
    lmi_gamma: float | None = None
    lmi_status: str | None = None
    noise_halfwidth_used: list | None = None
    rows_before_final_reduction: int | None = None
    first_step_set_scale: float | None = None
    recursive_feasibility_certified: bool | None = None
    P_minus_P_expected_min_eig: float | None = None
    input_blocks: list | None = None
    rows_before_blocking_reduction: int | None = None


@dataclass(frozen=True, eq=True)
class DesignInfo(_FieldMapping):
    """What the design of both loops reports beside the loops' own records.

    Attributes
    ----------
    linearization_time_s, interpolation_check_time_s, trim_schedule_time_s : float
    interpolation_error : dict
        Of :func:`~smpc_autopilot.uncertainty.interpolation_error`.
    models_fingerprint : str
    grid_models : int
    """

    linearization_time_s: float
    interpolation_check_time_s: float
    interpolation_error: dict
    models_fingerprint: str
    grid_models: int
    trim_schedule_time_s: float


@dataclass(frozen=True)
class LoopDesign:
    """Offline design of one loop (deviation coordinates, SI).

    Attributes
    ----------
    name : str
    states, inputs : tuple of str
    dt_s : float
    horizon_steps : int
    x_trim, u_trim : ndarray
        Nominal trim (absolute); dx = x - r with r the trim carrying the references.
    u_min, u_max : ndarray
        Absolute input limits (saturation).
    state_box : ndarray
        Half-widths of the state-deviation box.
    K, P, P_expected, S : ndarray
        Robust gain, robust terminal weight (used), expected-Lyapunov solution (reported),
        expected-cost matrix of z = [dx; v].
    G_v, G_t, G_x, G_ax, h : ndarray
        Online constraint rows (:mod:`smpc_autopilot.design`).
    v_lo, v_hi, dx_domain : ndarray
    spectral_radii : ndarray
        rho(A_g + B_g K) at every grid model.
    A_grid, B_grid : ndarray
        The grid models (for simulation and checks).
    lyap_vertex_max : ndarray
        max eig(Q + K'RK + A_cl,g' P A_cl,g - P) per grid model (<= 0).
    info : LoopDesignInfo
        Counts, times, samples, feasibility.
    G_u : ndarray (rows, m)
        Each row's sign on each input's limit (+1 upper, -1 lower, 0 a state row): a trim
        offset du_trim moves the right-hand side by ``- G_u du_trim``.
    """

    name: str
    states: tuple
    inputs: tuple
    dt_s: float
    horizon_steps: int
    x_trim: np.ndarray
    u_trim: np.ndarray
    u_min: np.ndarray
    u_max: np.ndarray
    state_box: np.ndarray
    K: np.ndarray
    P: np.ndarray
    P_expected: np.ndarray
    S: np.ndarray
    G_v: np.ndarray
    G_t: np.ndarray
    G_x: np.ndarray
    G_ax: np.ndarray
    h: np.ndarray
    v_lo: np.ndarray
    v_hi: np.ndarray
    dx_domain: np.ndarray
    spectral_radii: np.ndarray
    A_grid: np.ndarray
    B_grid: np.ndarray
    lyap_vertex_max: np.ndarray
    info: LoopDesignInfo
    G_u: np.ndarray | None = None

    @property
    def n(self) -> int:
        return len(self.states)

    @property
    def m(self) -> int:
        return len(self.inputs)

    @property
    def spectral_radius_max(self) -> float:
        return float(np.max(self.spectral_radii))

    def rhs(self, dx: np.ndarray, du_trim: np.ndarray | None = None) -> np.ndarray:
        """h - G_x dx - G_ax |dx| (- G_u du_trim with a scheduled trim offset)."""
        r = self.h - self.G_x @ dx - self.G_ax @ np.abs(dx)
        return r if du_trim is None else r - self.G_u @ du_trim

    def summary(self) -> dict:
        """The CLI's per-loop record."""
        info = self.info
        return {
            "samples_per_constraint": info.samples_per_constraint,
            "constraints_sampled": info.constraints_sampled,
            "constraints_after_reduction": info.constraints_after_reduction,
            "design_time_s": info.design_time_s,
            "K": self.K.tolist(),
            "spectral_radius_max": self.spectral_radius_max,
            "feasible_at_trim": info.feasible_at_trim,
            "feasible_share_quarter_box": info.feasible_share_quarter_box,
            "recursive_feasibility_certified": info.recursive_feasibility_certified,
            "reduction_method": info.reduction_method,
            "compress_cells": info.compress_cells,
            "counts_by_kind": info.counts_by_kind,
        }


@dataclass(frozen=True)
class SMPCDesign:
    """Both loops' designs plus where they came from."""

    settings: SMPCSettings
    longitudinal: LoopDesign
    lateral: LoopDesign
    cache_path: Path
    cache_hit: bool
    key: str
    info: DesignInfo
    trim_schedule: TrimSchedule | None = None

    @property
    def period_s(self) -> float:
        return self.settings.dt_s
