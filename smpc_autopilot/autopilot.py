"""The SMPC autopilot plug-in: measured state + references -> throttle, elevator, aileron.

Per loop, every ``period_s``: the reference state r is the trim at the airspeed reference
(:mod:`smpc_autopilot.trim_schedule`; the nominal trim when the design has no schedule) with
u_ref, h_ref (longitudinal) or phi_ref (lateral) in place of u, h or phi; dx = x - r; the QP
of :mod:`smpc_autopilot.qp` gives v* (its input rows shifted to the scheduled trim); the
command is

    u = sat(u_trim(u_ref) + K dx + v*_0),

saturated to the absolute limits (throttle 0..1, elevator and aileron +-0.2). Fallback when
the QP is infeasible, fails, or dx is outside the design domain: the robustly stabilizing
feedback ``u = sat(u_trim + K dx)`` (the terminal controller of the dual-mode scheme); in the
lateral loop by default a soft-constrained QP first (the same rows, each relaxed by one
common slack s >= 0 with a heavy penalty). The longitudinal loop does not use the soft QP by
default: minimising the largest row violation, it can hold the aircraft slow and low after
a turn (seen in JSBSim: u 2.5 m/s under its reference, 6.5 m below, throttle held at 0.3
while K dx asks for full throttle). Fallbacks are counted and reported per step. The
autopilot knows nothing of JSBSim.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .qp import LoopQP, QPSolution

__all__ = ["AttitudeReference", "ActuatorCommand", "LoopStepRecord", "AutopilotOutput",
           "SMPCAutopilot", "LoopController", "reference_state", "step_both"]


@dataclass(frozen=True)
class AttitudeReference:
    """References from guidance and the heading loop (SI)."""

    u_ref_mps: float
    h_ref_m: float
    phi_ref_rad: float


@dataclass(frozen=True)
class ActuatorCommand:
    """Absolute, saturated commands: throttle 0..1, elevator and aileron normalized."""

    throttle: float
    elevator: float
    aileron: float


@dataclass(frozen=True)
class LoopStepRecord:
    """One loop's step: QP status, iterations, solve time (build + solve, s), whether a
    fallback was applied (and which), the applied deviation input and dx."""

    status: str
    iterations: int
    solve_time_s: float
    fallback: bool
    fallback_kind: str
    du: tuple
    dx: tuple


@dataclass(frozen=True)
class AutopilotOutput:
    command: ActuatorCommand
    longitudinal: LoopStepRecord
    lateral: LoopStepRecord


G_MPS2 = 9.80665


def reference_state(x_trim: np.ndarray, states: tuple, reference: AttitudeReference,
                    phi_rate_ref_radps: float = 0.0) -> np.ndarray:
    """Trim state with u_ref, h_ref, phi_ref in place of the states of those names, and the
    body rates of the coordinated turn that the bank reference flies:

    .. math::

        \omega = \frac{g \tan\phi_{ref}}{u_{ref}}, \qquad
        p_{ref} = \dot\phi_{ref}, \qquad
        q_{ref} = \omega \sin\phi_{ref}, \qquad r_{ref} = \omega \cos\phi_{ref}

    (all zero wings level), so that rolling into and flying a turn at the commanded bank
    is no deviation.
    """
    r = np.array(x_trim, dtype=float)
    phi = reference.phi_ref_rad
    omega = G_MPS2 * np.tan(phi) / max(reference.u_ref_mps, 1.0)
    for name, val in (("u", reference.u_ref_mps), ("h", reference.h_ref_m),
                      ("phi", phi), ("p", phi_rate_ref_radps),
                      ("q", omega * np.sin(phi)), ("r", omega * np.cos(phi))):
        if name in states:
            r[states.index(name)] = val
    return r


class _SoftQP:
    """The design's rows relaxed by one slack: G y - s 1 <= rhs (state/terminal rows),
    first-step input rows kept hard, min cost + w s^2 + w s (w large)."""

    def __init__(self, loop, backend: str):
        import types

        kinds = np.array(loop.info.get("row_kinds", ["state"] * loop.G_v.shape[0]))
        soft = (kinds != "first_step_input").astype(float)
        nv = loop.G_v.shape[1]
        # augmented design: one more decision (the slack) appended to v
        G_v = np.hstack([loop.G_v, -soft[:, None]])
        G_t = np.hstack([loop.G_t, np.zeros((len(soft), 1))])
        S = np.zeros((loop.S.shape[0] + 1,) * 2)
        S[:-1, :-1] = loop.S
        S[-1, -1] = 1e4 * np.max(np.abs(loop.S[loop.n:, loop.n:]))
        self.nv = nv
        d = types.SimpleNamespace(
            S=S, G_v=G_v, G_t=G_t, G_x=loop.G_x, G_ax=loop.G_ax, h=loop.h, G_u=loop.G_u,
            v_lo=np.concatenate([loop.v_lo, [0.0]]), v_hi=np.concatenate([loop.v_hi, [1e3]]))
        self.qp = LoopQP(d, backend)

    def solve(self, dx, du_trim=None):
        sol = self.qp.solve(dx, du_trim)
        return QPSolution(v=sol.v[:self.nv], status=sol.status, ok=sol.ok,
                          iterations=sol.iterations, solve_time_s=sol.solve_time_s)


class LoopController:
    """One loop's online step (QP + policy + fallback) from a loop design."""

    def __init__(self, loop, backend: str = "piqp", soft_fallback: bool = True):
        self.loop = loop
        self.qp = LoopQP(loop, backend)
        self.soft = _SoftQP(loop, backend) if soft_fallback else None
        self.m = loop.m
        self.fallback_count = 0
        self.steps = 0

    def step(self, x: np.ndarray, r: np.ndarray, u_trim: np.ndarray | None = None
             ) -> tuple[np.ndarray, LoopStepRecord]:
        """One step about the reference state ``r`` and trim input ``u_trim`` (default: the
        design's trim)."""
        loop = self.loop
        dx = np.asarray(x, float) - r
        du_trim = None if u_trim is None else np.asarray(u_trim, float) - loop.u_trim
        self.steps += 1
        inside = bool(np.all(np.abs(dx) <= loop.dx_domain))
        sol = self.qp.solve(dx, du_trim) if inside else None
        kind = ""
        t_total = 0.0 if sol is None else sol.solve_time_s
        if sol is not None and sol.ok:
            v0 = sol.v[:self.m]
            status, iters = sol.status, sol.iterations
        else:
            status = "OUTSIDE_DOMAIN" if sol is None else sol.status
            iters = 0 if sol is None else sol.iterations
            soft = self.soft.solve(dx, du_trim) if self.soft is not None else None
            if soft is not None:
                t_total += soft.solve_time_s
                iters += soft.iterations
            if soft is not None and soft.ok:
                v0 = soft.v[:self.m]
                kind = "soft_qp"
            else:
                v0 = np.zeros(self.m)
                kind = "linear_feedback"
            self.fallback_count += 1
        du = loop.K @ dx + v0
        base = loop.u_trim if u_trim is None else u_trim
        u = np.clip(base + du, loop.u_min, loop.u_max)
        rec = LoopStepRecord(status=status, iterations=int(iters), solve_time_s=float(t_total),
                             fallback=bool(kind), fallback_kind=kind,
                             du=tuple(float(x) for x in du), dx=tuple(float(x) for x in dx))
        return u, rec


#: Loops whose fallback tries the soft-constrained QP first (see the module docstring).
SOFT_FALLBACK_LOOPS = ("lateral",)


def loop_controllers(long_design, lat_design, backend: str, soft_fallback
                     ) -> tuple[LoopController, LoopController]:
    """Both loops' controllers; ``soft_fallback`` as for :class:`SMPCAutopilot`."""
    def soft(name):
        return soft_fallback if isinstance(soft_fallback, bool) else name in soft_fallback
    return (LoopController(long_design, backend, soft("longitudinal")),
            LoopController(lat_design, backend, soft("lateral")))


class SMPCAutopilot:
    """Sample-based SMPC autopilot for both loops.

    Parameters
    ----------
    design : SMPCDesign
        From :func:`smpc_autopilot.design.design_smpc`.
    backend : str
        ``"piqp"`` (default) or ``"daqp"``.
    soft_fallback : bool or tuple of str
        Loops (``"longitudinal"``, ``"lateral"``) that try the soft-constrained QP before
        the linear-feedback fallback; True for both, False for neither. Default: lateral.
    """

    def __init__(self, design, backend: str = "piqp",
                 soft_fallback: bool | tuple = SOFT_FALLBACK_LOOPS):
        self.design = design
        self.period_s = float(design.longitudinal.dt_s)
        self.long, self.lat = loop_controllers(design.longitudinal, design.lateral, backend,
                                               soft_fallback)

    @property
    def fallback_counts(self) -> dict:
        return {"longitudinal": self.long.fallback_count, "lateral": self.lat.fallback_count,
                "steps": self.long.steps}

    def step(self, x_long, x_lat, reference: AttitudeReference) -> AutopilotOutput:
        """One 0.1 s step; x_long = [u, alpha, theta, q, h], x_lat = [v, p, r, phi] (SI)."""
        return step_both(self, self.design.trim_schedule, x_long, x_lat, reference)


def step_both(autopilot, schedule, x_long, x_lat, reference: AttitudeReference
              ) -> AutopilotOutput:
    """Both loops' step (``autopilot.long``, ``autopilot.lat``), the longitudinal one about
    the trim scheduled at ``u_ref``; the roll-rate reference is the bank reference's change
    since the previous step."""
    long, lat = autopilot.long, autopilot.lat
    L, T = long.loop, lat.loop
    previous = getattr(autopilot, "_phi_ref_previous", None)
    phi_rate = 0.0 if previous is None else (reference.phi_ref_rad - previous) / L.dt_s
    autopilot._phi_ref_previous = reference.phi_ref_rad
    if schedule is None:
        x_trim, u_trim = L.x_trim, None
    else:
        x_trim, u_trim = schedule.at(reference.u_ref_mps)
    u_long, rec_long = long.step(x_long, reference_state(x_trim, L.states, reference), u_trim)
    u_lat, rec_lat = lat.step(x_lat, reference_state(T.x_trim, T.states, reference, phi_rate))
    cmd = ActuatorCommand(throttle=float(u_long[0]), elevator=float(u_long[1]),
                          aileron=float(u_lat[0]))
    return AutopilotOutput(command=cmd, longitudinal=rec_long, lateral=rec_lat)
