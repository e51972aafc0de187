"""The online SMPC step as plain C99 for the paper's autopilot chip (ATXMEGA256A3U).

``python scripts/codegen_smpc.py [--settings TOML] [--out DIR]`` writes ``mh850_smpc.h``,
``mh850_smpc.c`` (the solver, the same for every design) and ``mh850_smpc_data.c`` (the
design's matrices as ``const`` data: ``__memx`` flash on AVR, where the data passes 64 KB,
plain ``const`` elsewhere) and ``mh850_smpc.json`` (sizes, solver constants). No heap, no
libm beyond ``sqrtf`` (avr-libc has it), single precision. One function per loop,

    int mh850_<loop>_step(const float x[n], const float r[n], const float u_trim[m],
                          float u[m], mh850_status *status)

is :meth:`~smpc_autopilot.autopilot.LoopController.regulate`: ``dx = x - r``; inside the
design domain the hard QP, else (or if it is infeasible) the exact-penalty soft QP, else
``u = sat(u_trim + K dx)``; the command is ``sat(u_trim + K dx + v*_0)``.

**The QP, reformulated exactly.** :class:`~smpc_autopilot.qp.LoopQP` solves, in y = [v; t],
``min 0.5 y'Hy + c'y`` with ``H = blkdiag(H_vv, rho I)``, rho = 1e-9, over
``G_v v + G_t t <= rhs``, ``|v| <= t``, bounds. Every ``G_t`` entry is >= 0 (checked), so at
the optimum ``t = |v|`` and the problem is ``min 0.5 v'(H_vv + rho I)v + c'v`` over
``G_v v + G_t |v| <= rhs``, bounds. Moving beta = lambda_min(H_vv)/2 of curvature from v to t,
``H~ = blkdiag(H_vv - beta I, (rho + beta) I)``, leaves that v-problem, hence v*, unchanged
and makes H~ well conditioned (rho = 1e-9 alone makes H's condition number 1e9), so a dual
method can use its Cholesky factor ``H~ = L L'`` computed offline.

**The hard QP: a dual active-set method** (Goldfarb & Idnani, Math. Prog. 1983): every
iterate is dual feasible, ``y = y0 - H~^-1 A_A' lambda_A`` with ``y0 = -H~^-1 c(dx)``; each
iteration takes the most violated row (rows scaled offline so that ``a_i' H~^-1 a_i = 1``),
moves along ``H~^-1 (a_p - A_A' r)``, the direction that keeps the active rows, and adds the
row or drops the active row whose multiplier reaches zero. Only ``H~^-1`` (dense) and the
rows (sparse) are stored. The Cholesky factor of the active rows' Gram matrix
``A_A H~^-1 A_A'`` grows by one column per addition (a triangular solve with stored
reciprocals of its diagonal: one ``sqrtf`` and one division per added row, none in the loops
over rows and columns) and is refactored after a drop. Warm start: the previous step's
active set, rows of negative multiplier dropped. When no row is violated after iterating,
the final active set's multipliers are computed again from scratch (``S lam = A_A y0 -
b_A``) with two steps of iterative refinement on the active rows' residual, and the rows
scanned once more: the iterations' rounding, accumulated in y's updates, stays out of the
solution. With it (and ``dependence_tol``) a T = 3 design's float step is within 6e-5 of
the double-precision Python step on every step of a 60 s paddy flight (without: 2.6e-2,
5 steps above 1e-4). With ny rows active (a vertex) a violated row
depends on them whatever rounding leaves of its projection: only a partial step (a drop) is
taken there. Iterations (additions and drops) are capped
at ``max_iterations``; reaching the cap, or a violated row that depends on the active ones
with no multiplier to give way (an infeasible QP), hands the step to the soft QP.

**The soft QP: accelerated projected gradient on its dual** (the exact-penalty QP of
:class:`~smpc_autopilot.qp.SoftLoopQP` with its slacks eliminated: each relaxed row's
multiplier lies in [0, mu] plus the slack's 1e-6 quadratic; the slacks' 1e3 cap is not
modelled), ``soft_iterations`` fixed iterations with step 1 / ||A H~^-1 A'||, one division
per iteration (the momentum factor). It serves only steps the hard QP cannot.

:func:`generate` writes the files; :func:`loop_data` holds the numbers and
:func:`reference_v` solves the reformulated QP in double precision (a check of the
reformulation against :class:`~smpc_autopilot.qp.LoopQP`).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

__all__ = ["CodegenSettings", "LoopCData", "loop_data", "generate",
           "HEADER_NAME", "SOURCE_NAME", "DATA_NAME", "MANIFEST_NAME", "LOOP_NAMES",
           "KIND_HARD", "KIND_SOFT", "KIND_FEEDBACK"]

HEADER_NAME = "mh850_smpc.h"
SOURCE_NAME = "mh850_smpc.c"
DATA_NAME = "mh850_smpc_data.c"
MANIFEST_NAME = "mh850_smpc.json"
LOOP_NAMES = ("longitudinal", "lateral")
#: ``mh850_status.kind``: what served the step (the Python step's hard / soft / feedback).
KIND_HARD, KIND_SOFT, KIND_FEEDBACK = 0, 1, 2
#: avr-gcc's largest object (16-bit size_t): no generated array may pass it.
AVR_OBJECT_BYTES = 32767
#: ``mh850_status.status`` codes.
STATUS_NAMES = ("SOLVED", "OUTSIDE_DOMAIN", "INFEASIBLE", "ITERATION_LIMIT", "SOFT_SOLVED",
                "SOFT_FAILED")


@dataclass(frozen=True)
class CodegenSettings:
    """Solver constants of the generated step.

    Attributes
    ----------
    max_iterations : int
        Cap on the hard QP's active-set iterations (additions + drops) per step.
    soft_iterations : int
        Fixed iterations of the soft QP's dual gradient method; 0: no soft QP, a step the
        hard QP does not serve gets ``sat(u_trim + K dx)`` (a bounded worst case).
    feasibility_tol : float
        A scaled row (``||L^-1 a_i|| = 1``) is violated above this.
    dependence_tol : float
        A violated row whose squared projection on the active rows' null space is below
        this depends on them. 1e-7: the rows have unit norm, so single precision computes
        that squared projection to about 1e-7; below it a row that only rounding violates
        was taken as independent and its step (violation over projection) moved a T = 3
        design's throttle by 1e-2.
    warm_start : bool
        When the unconstrained optimum is infeasible, start from the previous step's active
        set (True) or from no active row (False).
    """

    max_iterations: int = 100
    soft_iterations: int = 200
    feasibility_tol: float = 1e-7
    dependence_tol: float = 1e-7
    warm_start: bool = True

    def __post_init__(self) -> None:
        for name, low in (("max_iterations", 1), ("soft_iterations", 0)):
            val = getattr(self, name)
            if isinstance(val, bool) or not isinstance(val, int) or not (low <= val <= 65535):
                raise ValueError(f"{name}: expected an integer in {low}..65535, got {val!r}")
        for name in ("feasibility_tol", "dependence_tol"):
            val = getattr(self, name)
            if not (0.0 < float(val) < 1.0):
                raise ValueError(f"{name}: expected 0 < tol < 1, got {val!r}")


@dataclass(frozen=True)
class LoopCData:
    """The numbers of one loop's generated step (double precision; the C stores floats).

    Rows ``i`` of ``A`` (scaled) are: the design rows (``nd``, right-hand side
    ``h - G_x dx - G_ax |dx| - G_u du_trim``), the ``|v| <= t`` rows, then the bounds
    ``v <= v_hi`` and ``-v <= -v_lo`` (constant right-hand sides ``b_const``; t's bounds
    are implied at the optimum and left out).
    """

    name: str
    nx: int
    nu: int
    ny: int
    nv: int
    nd: int
    K: np.ndarray
    u_trim: np.ndarray
    u_min: np.ndarray
    u_max: np.ndarray
    dx_domain: np.ndarray
    H: np.ndarray          # the reformulated Hessian H~
    beta: float
    Y0: np.ndarray         # the unconstrained optimum y0 = -H~^-1 c(dx) = Y0 dx
    V_free: np.ndarray     # the v-problem's unconstrained optimum v* = V_free dx (t* = |v*|)
    h: np.ndarray
    Gx: np.ndarray
    Gax: np.ndarray
    Gu: np.ndarray
    b_const: np.ndarray
    A: np.ndarray          # scaled rows in y
    Hinv: np.ndarray       # H~^-1 (rows scaled so that a_i' H~^-1 a_i = 1)
    mu: np.ndarray         # soft rows' multiplier bound (scaled); -1: hard row
    e_quad: np.ndarray     # soft rows' prox factor e / (e + step), e the slack curvature
    step: float            # 1 / ||D' D||
    penalty: float

    @property
    def nr(self) -> int:
        return self.A.shape[0]


def loop_data(loop, penalty: float) -> LoopCData:
    """The generated step's numbers for a loop design and its soft QP's penalty mu (scaled
    cost units, :attr:`smpc_autopilot.qp.SoftLoopQP.penalty`)."""
    from .qp import LoopQP

    qp = LoopQP(loop, "daqp")
    nv, nt, n, m = qp.nv, qp.nt, loop.n, loop.m
    ny = nv + nt
    if qp.with_t and np.any(np.asarray(loop.G_t) < 0.0):
        raise ValueError(f"{loop.name}: G_t has negative entries; the |v| reformulation "
                         "needs G_t >= 0")
    H = qp.H.copy()
    beta = 0.0
    if qp.with_t:
        beta = 0.5 * float(np.linalg.eigvalsh(H[:nv, :nv]).min())
        H[:nv, :nv] -= beta * np.eye(nv)
        H[nv:, nv:] += beta * np.eye(nt)
    L = np.linalg.cholesky(H)          # H~ = L L' (positive definite: raises otherwise)
    Linv = np.linalg.inv(L)
    Hinv = Linv.T @ Linv
    Hinv = 0.5 * (Hinv + Hinv.T)
    nd = qp.m_design
    # bounds on v only: t >= |v| implies t >= 0, and t = |v| <= max(|v_lo|, |v_hi|) at the
    # optimum, so t's bounds are implied (and t >= 0 would make three rows active at every
    # v_i = t_i = 0, a degenerate vertex)
    eye = np.eye(ny)[:nv]
    A = np.vstack([qp.G, eye, -eye])
    b_const = np.concatenate([np.zeros(qp.G.shape[0] - nd), qp.y_hi[:nv], -qp.y_lo[:nv]])
    D = A @ Linv.T                      # rows L^-1 a_i
    scale = 1.0 / np.linalg.norm(D, axis=1)
    A = A * scale[:, None]
    D = D * scale[:, None]
    sd = scale[:nd]
    Gu = np.zeros((nd, m)) if qp._Gu is None else qp._Gu
    c_of_dx = np.zeros((ny, n))
    c_of_dx[:nv] = qp._Sxv2
    kinds = np.array(loop.info.get("row_kinds", ["state"] * nd))
    e_soft = 2e-6 + 1e-9   # SoftLoopQP's slack curvature 2 * 1e-6 plus LoopQP's rho
    mu = -np.ones(A.shape[0])
    eq = np.zeros(A.shape[0])
    soft = np.flatnonzero(kinds != "first_step_input")
    mu[soft] = penalty / scale[soft]
    step = 1.0 / float(np.linalg.eigvalsh(D.T @ D).max())
    e_scaled = e_soft / scale[soft] ** 2
    eq[soft] = e_scaled / (e_scaled + step)   # the prox factor of the slack's quadratic
    return LoopCData(
        name=loop.name, nx=n, nu=m, ny=ny, nv=nv, nd=nd, K=np.asarray(loop.K, float),
        u_trim=np.asarray(loop.u_trim, float), u_min=np.asarray(loop.u_min, float),
        u_max=np.asarray(loop.u_max, float), dx_domain=np.asarray(loop.dx_domain, float),
        H=H, beta=beta, Y0=-Hinv @ c_of_dx,
        V_free=qp.free_map,
        h=qp._h * sd, Gx=qp._Gx * sd[:, None],
        Gax=qp._Gax * sd[:, None], Gu=Gu * sd[:, None], b_const=b_const * scale[nd:], A=A,
        Hinv=Hinv, mu=mu, e_quad=eq, step=step, penalty=float(penalty))


def reference_v(data: LoopCData, dx: np.ndarray, du_trim: np.ndarray) -> np.ndarray | None:
    """The reformulated hard QP solved in double precision by DAQP (None if infeasible):
    its v must equal :class:`~smpc_autopilot.qp.LoopQP`'s (the reformulation is exact)."""
    import daqp

    c = -data.H @ (data.Y0 @ dx)
    b = np.concatenate([data.h - data.Gx @ dx - data.Gax @ np.abs(dx) - data.Gu @ du_trim,
                        data.b_const])
    x, _f, flag, _info = daqp.solve(data.H, c, data.A, b, np.full(len(b), -1e30),
                                    np.zeros(len(b), dtype=np.int32))
    return np.asarray(x)[:data.nv] if flag in (1, 2) else None


# ----------------------------------------------------------------------------- C text
def _floats(a: np.ndarray) -> str:
    flat = np.asarray(a, dtype=np.float32).ravel()
    items = [float_literal(v) for v in flat]
    lines = [", ".join(items[i:i + 8]) for i in range(0, len(items), 8)]
    return "{\n  " + ",\n  ".join(lines) + "\n}" if items else "{ 0.0f }"


def float_literal(v) -> str:
    if not np.isfinite(v):
        raise ValueError("a generated matrix has a non-finite entry")
    text = f"{float(v):.9g}"
    if not any(ch in text for ch in ".e"):
        text += ".0"
    return text + "f"


def _ints(a) -> str:
    items = [str(int(v)) for v in a]
    lines = [", ".join(items[i:i + 16]) for i in range(0, len(items), 16)]
    return "{\n  " + ",\n  ".join(lines) + "\n}" if items else "{ 0 }"


def _csr(A: np.ndarray):
    rowptr, cols, vals = [0], [], []
    for row in A:
        nz = np.flatnonzero(row != 0.0)
        cols.extend(nz.tolist())
        vals.extend(row[nz].tolist())
        rowptr.append(len(cols))
    return np.array(rowptr), np.array(cols), np.array(vals)


_HEADER = """\
/* Generated by smpc_autopilot.codegen (design {key}). Do not edit. */
#ifndef MH850_SMPC_H
#define MH850_SMPC_H
#include <stdint.h>

#if defined(__AVR__)
#define MH850_FLASH __memx   /* 24-bit flash pointers: the data passes 64 KB */
#else
#define MH850_FLASH
#endif

#define MH850_KIND_HARD 0
#define MH850_KIND_SOFT 1
#define MH850_KIND_FEEDBACK 2
#define MH850_SOLVED 0
#define MH850_OUTSIDE_DOMAIN 1
#define MH850_INFEASIBLE 2
#define MH850_ITERATION_LIMIT 3
#define MH850_SOFT_SOLVED 4
#define MH850_SOFT_FAILED 5

typedef struct {{
  uint8_t kind;        /* MH850_KIND_*: what served the step */
  uint8_t status;      /* the hard QP's outcome (MH850_SOLVED ... MH850_ITERATION_LIMIT) */
  uint8_t active;      /* rows in the hard QP's final active set */
  uint16_t iterations; /* hard QP iterations (additions + drops, warm start included) */
  uint16_t soft_iterations;
}} mh850_status;

typedef struct {{
  uint8_t nx, nu, ny, nv;
  uint16_t nr, nd;
  const MH850_FLASH float *K, *u_trim, *u_min, *u_max, *dx_domain;
  const MH850_FLASH float *Y0, *Vfree, *h, *Gx, *Gax, *Gu, *b_const;
  const MH850_FLASH uint16_t *rowptr;
  const MH850_FLASH uint8_t *col;
  const MH850_FLASH float *val, *Hinv, *mu, *e_quad;
  float step, feas_tol, dep_tol;
  uint16_t max_iterations, soft_iterations;
  uint8_t warm_start;
}} mh850_loop;

typedef struct {{
  uint16_t *active;    /* the warm start: row indices of the last active set */
  uint8_t nactive;
}} mh850_memory;

extern const mh850_loop mh850_longitudinal;
extern const mh850_loop mh850_lateral;

/* One loop step (LoopController.regulate): x measured state, r reference state, u_trim the
   reference input (absolute); u the saturated command. Returns status->kind. */
int mh850_loop_step(const mh850_loop *L, mh850_memory *mem, const float *x, const float *r,
                    const float *u_trim, float *u, mh850_status *status);
{prototypes}
/* Forget both loops' warm starts. */
void mh850_reset(void);
#endif
"""

_SOURCE = r"""/* The SMPC loop step: dual active-set hard QP, dual gradient soft QP, feedback fallback.
   Generated by smpc_autopilot.codegen; the solver is the same for every design
   (smpc_autopilot/codegen.py explains the method). C99, no heap, sqrtf only. */
#include <math.h>
#include "mh850_smpc.h"

#define NYMAX MH850_NYMAX
#define NRMAX MH850_NRMAX
#define NDMAX MH850_NDMAX
#define QMAX MH850_NYMAX
#define NXMAX MH850_NXMAX

/* one workspace for both loops: they run one after the other */
static float ws_y[NYMAX], ws_y0[NYMAX], ws_z[NYMAX], ws_e[NYMAX], ws_h[NYMAX], ws_b[NDMAX];
static float ws_dx[NXMAX], ws_lam[QMAX + 1], ws_r[QMAX], ws_x[QMAX], ws_rinv[QMAX];
static uint16_t ws_act[QMAX];
static uint8_t ws_flag[(NRMAX + 7) / 8];
static union {
  float R[QMAX * (QMAX + 1) / 2];             /* active Gram matrix factor, packed columns */
  struct { float lam[NRMAX]; float prev[NRMAX]; } f; /* the soft QP's multipliers */
} ws;
static uint8_t ws_q;

#define FLAG_SET(i) (ws_flag[(i) >> 3] |= (uint8_t)(1u << ((i) & 7)))
#define FLAG_CLR(i) (ws_flag[(i) >> 3] &= (uint8_t)~(1u << ((i) & 7)))
#define FLAG_GET(i) (ws_flag[(i) >> 3] & (1u << ((i) & 7)))
#define RCOL(k) (ws.R + ((uint16_t)(k) * ((k) + 1)) / 2)

static float row_b(const mh850_loop *L, uint16_t i) {
  return i < L->nd ? ws_b[i] : L->b_const[i - L->nd];
}

/* a_i' y (sparse row of A) */
static float row_dot(const mh850_loop *L, uint16_t i, const float *y) {
  float s = 0.0f;
  for (uint16_t k = L->rowptr[i]; k < L->rowptr[i + 1]; k++) s += L->val[k] * y[L->col[k]];
  return s;
}

/* v += c a_i */
static void row_axpy(const mh850_loop *L, uint16_t i, float c, float *v) {
  for (uint16_t k = L->rowptr[i]; k < L->rowptr[i + 1]; k++) v[L->col[k]] += c * L->val[k];
}

/* out = H~^-1 v (dense, symmetric) */
static void hinv(const mh850_loop *L, const float *v, float *out) {
  const uint8_t ny = L->ny;
  for (uint8_t i = 0; i < ny; i++) {
    const MH850_FLASH float *row = L->Hinv + (uint16_t)i * ny;
    float s = 0.0f;
    for (uint8_t j = 0; j < ny; j++) s += row[j] * v[j];
    out[i] = s;
  }
}

/* ws_h = H~^-1 a_p (sparse a_p: columns of H~^-1) */
static void hinv_row(const mh850_loop *L, uint16_t p) {
  const uint8_t ny = L->ny;
  for (uint8_t i = 0; i < ny; i++) ws_h[i] = 0.0f;
  for (uint16_t k = L->rowptr[p]; k < L->rowptr[p + 1]; k++) {
    const MH850_FLASH float *col = L->Hinv + (uint16_t)L->col[k] * ny;
    float a = L->val[k];
    for (uint8_t i = 0; i < ny; i++) ws_h[i] += a * col[i];
  }
}

/* ws_x = R'^-1 ws_x (forward substitution), first q active rows */
static void forward(uint8_t q) {
  for (uint8_t i = 0; i < q; i++) {
    const float *ci = RCOL(i);
    float s = ws_x[i];
    for (uint8_t j = 0; j < i; j++) s -= ci[j] * ws_x[j];
    ws_x[i] = s * ws_rinv[i];
  }
}

/* ws_r = R^-1 ws_x (back substitution) */
static void backward(uint8_t q) {
  for (int16_t i = (int16_t)q - 1; i >= 0; i--) {
    float s = ws_x[i];
    for (uint8_t j = (uint8_t)(i + 1); j < q; j++) s -= RCOL(j)[i] * ws_r[j];
    ws_r[i] = s * ws_rinv[i];
  }
}

/* ws_h = H~^-1 a_p and ws_x = R'^-1 A_A H~^-1 a_p */
static void gram_column(const mh850_loop *L, uint16_t p, uint8_t q) {
  hinv_row(L, p);
  for (uint8_t j = 0; j < q; j++) ws_x[j] = row_dot(L, ws_act[j], ws_h);
  forward(q);
}

/* append row p as column ws_q of the factor (ws_x its off-diagonal part, zz the squared
   diagonal); returns 0 when the row depends on the active ones */
static uint8_t append(const mh850_loop *L, uint16_t p, float zz) {
  if (zz <= L->dep_tol || ws_q >= L->ny) return 0;
  float *c = RCOL(ws_q);
  for (uint8_t j = 0; j < ws_q; j++) c[j] = ws_x[j];
  float d = sqrtf(zz);
  c[ws_q] = d;
  ws_rinv[ws_q] = 1.0f / d;
  ws_act[ws_q] = p;
  FLAG_SET(p);
  ws_q++;
  return 1;
}

/* factor the active list ws_act[0..n) again (after a drop, at warm start), skipping
   dependent rows; multipliers follow their rows */
static void rebuild(const mh850_loop *L, uint8_t n) {
  ws_q = 0;
  for (uint8_t k = 0; k < n; k++) {
    uint16_t p = ws_act[k];
    float lam = ws_lam[k];
    FLAG_CLR(p);
    uint8_t q = ws_q;
    gram_column(L, p, q);
    float xx = 0.0f;
    for (uint8_t j = 0; j < q; j++) xx += ws_x[j] * ws_x[j];
    if (append(L, p, row_dot(L, p, ws_h) - xx)) ws_lam[q] = lam;
  }
}

static void drop(const mh850_loop *L, uint8_t k) {
  uint8_t n = ws_q;
  FLAG_CLR(ws_act[k]);
  for (uint8_t j = k; j + 1 < n; j++) { ws_act[j] = ws_act[j + 1]; ws_lam[j] = ws_lam[j + 1]; }
  rebuild(L, (uint8_t)(n - 1));
}

/* y = y0 - H~^-1 A_A' lam */
static void primal(const mh850_loop *L) {
  const uint8_t ny = L->ny;
  for (uint8_t i = 0; i < ny; i++) ws_e[i] = 0.0f;
  for (uint8_t j = 0; j < ws_q; j++) row_axpy(L, ws_act[j], ws_lam[j], ws_e);
  hinv(L, ws_e, ws_y);
  for (uint8_t i = 0; i < ny; i++) ws_y[i] = ws_y0[i] - ws_y[i];
}

/* the active rows' multipliers: ws_lam = S^-1 (A_A at - b_A) (at = y0: from scratch), or
   ws_lam += that (at = y: a refinement step on the active rows' residual) */
static void active_multipliers(const mh850_loop *L, const float *at, uint8_t add) {
  for (uint8_t j = 0; j < ws_q; j++) ws_x[j] = row_dot(L, ws_act[j], at) - row_b(L, ws_act[j]);
  forward(ws_q);
  backward(ws_q);
  for (uint8_t j = 0; j < ws_q; j++) ws_lam[j] = add ? ws_lam[j] + ws_r[j] : ws_r[j];
}

/* the equality-constrained optimum on the warm-start rows, dropping negative multipliers */
static void warm_start(const mh850_loop *L, mh850_memory *mem, uint16_t *iters) {
  uint8_t n = mem->nactive;
  for (uint8_t k = 0; k < n; k++) { ws_act[k] = mem->active[k]; ws_lam[k] = 0.0f; }
  rebuild(L, n);
  while (ws_q > 0) {
    active_multipliers(L, ws_y0, 0);
    uint8_t worst = 0;
    for (uint8_t j = 0; j < ws_q; j++)
      if (ws_lam[j] < ws_lam[worst]) worst = j;
    if (ws_lam[worst] >= 0.0f) break;
    drop(L, worst);
    (*iters)++;
  }
  primal(L);
}

/* the final active set's multipliers from scratch, S lam = A_A y0 - b_A, then two steps of
   iterative refinement, lam += S^-1 (A_A y - b_A): the iterations' rounding, accumulated
   in y's updates, left out of the solution */
static void refine(const mh850_loop *L) {
  for (uint8_t pass = 0; pass < 3; pass++) {
    active_multipliers(L, pass ? ws_y : ws_y0, pass);
    primal(L);
  }
}

/* 1 when y meets every row (stops at the first violated one) */
static uint8_t feasible(const mh850_loop *L, const float *y) {
  for (uint16_t i = 0; i < L->nr; i++)
    if (row_dot(L, i, y) - row_b(L, i) > L->feas_tol) return 0;
  return 1;
}

/* the hard QP; returns MH850_SOLVED, MH850_INFEASIBLE or MH850_ITERATION_LIMIT */
static uint8_t hard_qp(const mh850_loop *L, mh850_memory *mem, uint16_t *iters) {
  const uint8_t ny = L->ny;
  for (uint16_t i = 0; i < (NRMAX + 7) / 8; i++) ws_flag[i] = 0;
  *iters = 0;
  ws_q = 0;
  /* the unconstrained optimum first, v* = V dx with t* = |v*| (exact: the v-problem is
     strictly convex), as in the Python step: most steps end here */
  const uint8_t nv = L->nv;
  for (uint8_t i = 0; i < nv; i++) {
    const MH850_FLASH float *row = L->Vfree + (uint16_t)i * L->nx;
    float s = 0.0f;
    for (uint8_t k = 0; k < L->nx; k++) s += row[k] * ws_dx[k];
    ws_y[i] = s;
  }
  for (uint8_t i = nv; i < ny; i++) ws_y[i] = ws_y[i - nv] < 0.0f ? -ws_y[i - nv] : ws_y[i - nv];
  if (feasible(L, ws_y)) return MH850_SOLVED;
  if (L->warm_start) warm_start(L, mem, iters);
  else for (uint8_t i = 0; i < ny; i++) ws_y[i] = ws_y0[i];
  uint8_t refined = 0;
  for (;;) {
    uint16_t p = 0xFFFF;       /* the most violated row */
    float sp = L->feas_tol;
    for (uint16_t i = 0; i < L->nr; i++) {
      if (FLAG_GET(i)) continue;
      float s = row_dot(L, i, ws_y) - row_b(L, i);
      if (s > sp) { sp = s; p = i; }
    }
    if (p == 0xFFFF) {
      if (*iters == 0 || refined) return MH850_SOLVED;
      refine(L);      /* then scan the refined point's rows once more */
      refined = 1;
      continue;
    }
    float lamp = 0.0f;
    for (;;) {
      if (*iters >= L->max_iterations) return MH850_ITERATION_LIMIT;
      (*iters)++;
      /* r = S^-1 A_A H~^-1 a_p;  z = H~^-1 (a_p - A_A' r), the primal direction */
      gram_column(L, p, ws_q);
      backward(ws_q);
      for (uint8_t i = 0; i < ny; i++) ws_e[i] = 0.0f;
      row_axpy(L, p, 1.0f, ws_e);
      for (uint8_t j = 0; j < ws_q; j++) row_axpy(L, ws_act[j], -ws_r[j], ws_e);
      hinv(L, ws_e, ws_z);
      float zz = 0.0f;
      for (uint8_t i = 0; i < ny; i++) zz += ws_e[i] * ws_z[i];
      /* partial step: the active multiplier that reaches zero first (compared without
         division: lam_j / r_j < lam_k / r_k  <=>  lam_j r_k < lam_k r_j) */
      int16_t k = -1;
      for (uint8_t j = 0; j < ws_q; j++) {
        if (ws_r[j] <= 0.0f) continue;
        if (k < 0 || ws_lam[j] * ws_r[k] < ws_lam[k] * ws_r[j]) k = j;
      }
      /* with ny rows active the active set spans the space: a new row depends on them
         whatever rounding leaves of its projection (a full step there would move y off
         the active rows, and the row could not be added) */
      uint8_t full = zz > L->dep_tol && ws_q < ny;
      if (!full && k < 0) return MH850_INFEASIBLE;
      float t;
      if (full && (k < 0 || sp * ws_r[k] <= ws_lam[k] * zz)) {
        t = sp / zz;
      } else {
        t = ws_lam[k] / ws_r[k];
        full = 0;
      }
      for (uint8_t i = 0; i < ny; i++) ws_y[i] -= t * ws_z[i];
      for (uint8_t j = 0; j < ws_q; j++) ws_lam[j] -= t * ws_r[j];
      lamp += t;
      sp -= t * zz;
      if (full) {   /* ws_x holds R'^-1 A_A H~^-1 a_p: the factor's new column */
        uint8_t q0 = ws_q;
        if (append(L, p, zz)) ws_lam[q0] = lamp;
        break;
      }
      ws_lam[k] = 0.0f;
      drop(L, (uint8_t)k);
    }
  }
}

/* y = y0 - H~^-1 A' lam over all rows (zero multipliers skipped) */
static void soft_primal(const mh850_loop *L, const float *lam) {
  const uint8_t ny = L->ny;
  for (uint8_t i = 0; i < ny; i++) ws_e[i] = 0.0f;
  for (uint16_t j = 0; j < L->nr; j++)
    if (lam[j] != 0.0f) row_axpy(L, j, lam[j], ws_e);
  hinv(L, ws_e, ws_y);
  for (uint8_t i = 0; i < ny; i++) ws_y[i] = ws_y0[i] - ws_y[i];
}

/* the soft QP: accelerated projected gradient on the dual, a fixed number of iterations */
static uint8_t soft_qp(const mh850_loop *L, uint16_t iters) {
  const uint16_t nr = L->nr;
  for (uint16_t i = 0; i < nr; i++) { ws.f.lam[i] = 0.0f; ws.f.prev[i] = 0.0f; }
  for (uint16_t it = 0; it < iters; it++) {
    float mom = (float)it / (float)(it + 3);
    for (uint16_t j = 0; j < nr; j++) {   /* prev <- lam, lam <- extrapolated */
      float l = ws.f.lam[j];
      ws.f.lam[j] = l + mom * (l - ws.f.prev[j]);
      ws.f.prev[j] = l;
    }
    soft_primal(L, ws.f.lam);
    for (uint16_t j = 0; j < nr; j++) {
      float v = ws.f.lam[j] + L->step * (row_dot(L, j, ws_y) - row_b(L, j));
      float mu = L->mu[j];
      if (v < 0.0f) v = 0.0f;
      else if (mu >= 0.0f && v > mu) v = mu + (v - mu) * L->e_quad[j];  /* slack's prox */
      ws.f.lam[j] = v;
    }
  }
  soft_primal(L, ws.f.lam);
  for (uint8_t i = 0; i < L->ny; i++)
    if (!(ws_y[i] == ws_y[i]) || ws_y[i] > 1e30f || ws_y[i] < -1e30f) return MH850_SOFT_FAILED;
  return MH850_SOFT_SOLVED;
}

int mh850_loop_step(const mh850_loop *L, mh850_memory *mem, const float *x, const float *r,
                    const float *u_trim, float *u, mh850_status *st) {
  const uint8_t nx = L->nx, nu = L->nu;
  uint8_t inside = 1;
  for (uint8_t i = 0; i < nx; i++) {
    ws_dx[i] = x[i] - r[i];
    float a = ws_dx[i] < 0.0f ? -ws_dx[i] : ws_dx[i];
    if (a > L->dx_domain[i]) inside = 0;
  }
  float du[MH850_NUMAX];
  for (uint8_t j = 0; j < nu; j++) du[j] = u_trim[j] - L->u_trim[j];
  /* y0 = -H~^-1 c(dx); b = h - Gx dx - Gax |dx| - Gu du_trim (scaled rows) */
  for (uint8_t i = 0; i < L->ny; i++) {
    const MH850_FLASH float *row = L->Y0 + (uint16_t)i * nx;
    float s = 0.0f;
    for (uint8_t k = 0; k < nx; k++) s += row[k] * ws_dx[k];
    ws_y0[i] = s;
  }
  for (uint16_t i = 0; i < L->nd; i++) {
    const MH850_FLASH float *gx = L->Gx + (uint16_t)(i * nx);
    const MH850_FLASH float *ga = L->Gax + (uint16_t)(i * nx);
    const MH850_FLASH float *gu = L->Gu + (uint16_t)(i * nu);
    float s = L->h[i];
    for (uint8_t k = 0; k < nx; k++) {
      float a = ws_dx[k] < 0.0f ? -ws_dx[k] : ws_dx[k];
      s -= gx[k] * ws_dx[k] + ga[k] * a;
    }
    for (uint8_t k = 0; k < nu; k++) s -= gu[k] * du[k];
    ws_b[i] = s;
  }
  st->iterations = 0;
  st->soft_iterations = 0;
  st->active = 0;
  uint8_t status = MH850_OUTSIDE_DOMAIN, kind;
  if (inside) {
    status = hard_qp(L, mem, &st->iterations);
    st->active = ws_q;
    mem->nactive = 0;
    /* a capped solve's active set (dual feasible) is still the next step's best start */
    if (status == MH850_SOLVED || status == MH850_ITERATION_LIMIT) {
      mem->nactive = ws_q;
      for (uint8_t j = 0; j < ws_q; j++) mem->active[j] = ws_act[j];
    }
  }
  st->status = status;
  kind = MH850_KIND_HARD;
  if (status != MH850_SOLVED) {
    st->soft_iterations = L->soft_iterations;
    kind = L->soft_iterations > 0 && soft_qp(L, L->soft_iterations) == MH850_SOFT_SOLVED
               ? MH850_KIND_SOFT : MH850_KIND_FEEDBACK;
  }
  if (kind != MH850_KIND_FEEDBACK)   /* a non-finite solution never reaches the actuators */
    for (uint8_t j = 0; j < nu; j++)
      if (!(ws_y[j] == ws_y[j]) || ws_y[j] > 1e30f || ws_y[j] < -1e30f) kind = MH850_KIND_FEEDBACK;
  st->kind = kind;
  for (uint8_t j = 0; j < nu; j++) {
    const MH850_FLASH float *k = L->K + (uint16_t)j * nx;
    float v = kind == MH850_KIND_FEEDBACK ? 0.0f : ws_y[j];
    for (uint8_t i = 0; i < nx; i++) v += k[i] * ws_dx[i];
    float c = u_trim[j] + v;
    if (c < L->u_min[j]) c = L->u_min[j];
    if (c > L->u_max[j]) c = L->u_max[j];
    u[j] = c;
  }
  return kind;
}
"""


def _loop_c(d: LoopCData, cs: CodegenSettings, tag: str) -> str:
    rowptr, cols, vals = _csr(d.A)
    arrays = [("K", d.K), ("u_trim", d.u_trim), ("u_min", d.u_min), ("u_max", d.u_max),
              ("dx_domain", d.dx_domain), ("Y0", d.Y0), ("Vfree", d.V_free), ("h", d.h),
              ("Gx", d.Gx),
              ("Gax", d.Gax), ("Gu", d.Gu), ("b_const", d.b_const), ("val", vals),
              ("Hinv", d.Hinv), ("mu", d.mu), ("e_quad", d.e_quad)]
    out = [f"/* {d.name}: {d.nx} states, {d.nu} inputs, {d.ny} decisions, {d.nr} rows "
           f"({d.nd} design rows), beta = {d.beta:.6g}, mu = {d.penalty:.6g} */"]
    for name, arr in arrays:
        if np.asarray(arr).size * 4 > AVR_OBJECT_BYTES:
            raise ValueError(f"{d.name}: {name} has {np.asarray(arr).size * 4} bytes, more than "
                             f"avr-gcc's largest object ({AVR_OBJECT_BYTES} bytes)")
        out.append(f"static const MH850_FLASH float {tag}_{name}[] = {_floats(arr)};")
    out.append(f"static const MH850_FLASH uint16_t {tag}_rowptr[] = {_ints(rowptr)};")
    out.append(f"static const MH850_FLASH uint8_t {tag}_col[] = {_ints(cols)};")
    out.append(f"static uint16_t {tag}_active[{d.ny}];")
    fields = ", ".join(f".{name} = {tag}_{name}" for name, _ in arrays)
    out.append(
        f"const mh850_loop mh850_{d.name} = {{ .nx = {d.nx}, .nu = {d.nu}, .ny = {d.ny}, "
        f".nv = {d.nv}, "
        f".nr = {d.nr}, .nd = {d.nd}, {fields}, .rowptr = {tag}_rowptr, .col = {tag}_col, "
        f".step = {d.step:.9g}f, .feas_tol = {cs.feasibility_tol:.9g}f, "
        f".dep_tol = {cs.dependence_tol:.9g}f, .max_iterations = {cs.max_iterations}, "
        f".soft_iterations = {cs.soft_iterations}, .warm_start = {int(cs.warm_start)} }};")
    out.append(f"static mh850_memory {tag}_memory = {{ {tag}_active, 0 }};")
    args = "const float x[{n}], const float r[{n}], const float u_trim[{m}], float u[{m}]"
    out.append(f"int mh850_{d.name}_step({args.format(n=d.nx, m=d.nu)}, mh850_status *status) "
               f"{{\n  return mh850_loop_step(&mh850_{d.name}, &{tag}_memory, x, r, u_trim, u, "
               "status);\n}")
    return "\n".join(out)


def generate(design, out_dir: str | Path, settings: CodegenSettings | None = None,
             penalties: dict | None = None) -> dict:
    """Write the C files for ``design`` (an :class:`~smpc_autopilot.design.SMPCDesign`)
    into ``out_dir``; returns the manifest (also written as ``mh850_smpc.json``).

    ``penalties`` maps a loop name to its soft QP's mu (default: the one
    :class:`~smpc_autopilot.autopilot.LoopController` computes for that loop)."""
    from .autopilot import PENALTY_MARGIN
    from .qp import estimate_multiplier_bound

    cs = settings or CodegenSettings()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    loops = (design.longitudinal, design.lateral)
    datas = []
    for loop in loops:
        mu = (penalties or {}).get(loop.name)
        if mu is None:
            mu = PENALTY_MARGIN * estimate_multiplier_bound(loop)
        d = loop_data(loop, mu)
        if d.nr >= 65535 or d.ny > 255 or np.count_nonzero(d.A) >= 65535:
            raise ValueError(f"{loop.name}: {d.nr} rows x {d.ny} decisions is beyond the "
                             "generated step's 16-bit indices")
        datas.append(d)
    key = getattr(design, "key", "")
    protos = "\n".join(
        f"int mh850_{d.name}_step(const float x[{d.nx}], const float r[{d.nx}], "
        f"const float u_trim[{d.nu}], float u[{d.nu}], mh850_status *status);" for d in datas)
    header = _HEADER.format(key=key, prototypes=protos)
    sizes = (f"#define MH850_NYMAX {max(d.ny for d in datas)}\n"
             f"#define MH850_NUMAX {max(d.nu for d in datas)}\n"
             f"#define MH850_NRMAX {max(d.nr for d in datas)}\n"
             f"#define MH850_NDMAX {max(d.nd for d in datas)}\n"
             f"#define MH850_NXMAX {max(d.nx for d in datas)}\n")
    header = header.replace("#define MH850_KIND_HARD 0", sizes + "#define MH850_KIND_HARD 0")
    data_c = ["/* Generated by smpc_autopilot.codegen: the design's matrices. */",
              '#include "mh850_smpc.h"']
    data_c += [_loop_c(d, cs, f"d{i}") for i, d in enumerate(datas)]
    data_c.append("void mh850_reset(void) { d0_memory.nactive = 0; d1_memory.nactive = 0; }")
    (out / HEADER_NAME).write_text(header)
    (out / SOURCE_NAME).write_text(_SOURCE)
    (out / DATA_NAME).write_text("\n".join(data_c) + "\n")
    manifest = {
        "design_key": key,
        "settings": {k: getattr(cs, k) for k in CodegenSettings.__dataclass_fields__},
        "loops": {d.name: {"states": d.nx, "inputs": d.nu, "decisions": d.ny,
                           "design_rows": d.nd, "rows": d.nr,
                           "nonzeros": int(np.count_nonzero(d.A)), "beta": d.beta,
                           "penalty": d.penalty, "soft_step": d.step,
                           "flash_floats": int(sum(np.asarray(a).size for a in (
                               d.K, d.Y0, d.h, d.Gx, d.Gax, d.Gu, d.b_const, d.Hinv,
                               d.mu, d.e_quad)) + np.count_nonzero(d.A))}
                  for d in datas},
        "files": [HEADER_NAME, SOURCE_NAME, DATA_NAME],
    }
    (out / MANIFEST_NAME).write_text(json.dumps(manifest, indent=2) + "\n")
    return manifest
