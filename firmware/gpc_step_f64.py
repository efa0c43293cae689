"""The float64 reference controller: the GPC step in double precision.

It is the algorithm the fixed-point firmware (:mod:`firmware.gpc_step`) implements,
line for line, with the same parameter and state layout (:mod:`firmware.layout`) so
that both plug into the same loop. The parameter array is packed on the host
(``host_tools.design.pack``). Per call, with ``y`` the measured rate and ``SP`` the set-point:

1. ``y`` and ``SP`` are clamped to the rate full scale; ``y`` enters the history;
2. prediction error ``e = y - y'(t|t-1)`` and its integral ``E``, each clamped to
   ``+-E_max``;
3. for rows j = 1..p: free response ``f_j = F_j yhist + H_j duhist``, softened
   reference ``w_j = alpha w_{j-1} + (1 - alpha) SP`` (``w_0 = y``), and
   ``acc += k_j (w_j - f_j)``;
4. increment ``du = acc - kc s`` (``s`` = 0, ``e`` or ``E``), clamped to
   ``+-du_max``; code ``u = u(t-1) + du`` clamped to ``+-u_max``; the applied
   increment enters the increment history;
5. next one-step prediction ``y'(t+1|t) = f_1 + g_1 du + c1 s``;
6. the code written to the FPGA is ``floor(u + 1/2)``.

The constrained step (:func:`gpc_qp_step_f64`) replaces step 4's ``du`` by the first
move of the constrained problem (:mod:`firmware.qp_solve_f64`); steps 1-3, 5 and 6 are
the same functions.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from firmware import layout as L
from firmware import qp_layout as Q
from firmware.qp_solve_f64 import qp_first_move_f64


@njit(inline="always", cache=True, nogil=True)
def measure_f64(st, prm, rate_meas_dps, rate_ref_dps, na1, mode):
    """Steps 1-2: ``(y, SP, s)``."""
    y_max = prm[L.PRM_RATE_MAX]
    e_max = prm[L.PRM_E_MAX]
    y = min(max(rate_meas_dps, -y_max), y_max)
    sp = min(max(rate_ref_dps, -y_max), y_max)
    for i in range(na1 - 1, 0, -1):
        st[L.ST_YH + i] = st[L.ST_YH + i - 1]
    st[L.ST_YH] = y
    e = min(max(y - st[L.ST_PRED], -e_max), e_max)
    big_e = min(max(st[L.ST_E] + e, -e_max), e_max)
    st[L.ST_ERR] = e
    st[L.ST_E] = big_e
    s = 0.0
    if mode == L.MODE_ERROR:
        s = e
    elif mode == L.MODE_INTEGRAL:
        s = big_e
    st[L.ST_CORR] = s
    return y, sp, s


@njit(inline="always", cache=True, nogil=True)
def free_f64(st, prm, j, na1, nb):
    """Row ``j`` of the free response, ``F_j yhist + H_j duhist``."""
    f = 0.0
    for i in range(na1):
        f += prm[L.PRM_F + j * L.NA1_MAX + i] * st[L.ST_YH + i]
    for i in range(nb):
        f += prm[L.PRM_H + j * L.NB_MAX + i] * st[L.ST_DUH + i]
    return f


@njit(inline="always", cache=True, nogil=True)
def apply_f64(st, prm, du, s, free1, nb):
    """Steps 4 (the clamp), 5 and 6 for the increment ``du``: returns the code."""
    du_max = prm[L.PRM_DU_MAX]
    u_max = prm[L.PRM_U_MAX]
    u_prev = st[L.ST_U]
    clamped = du > du_max or du < -du_max
    du = min(max(du, -du_max), du_max)
    u = u_prev + du
    clamped = clamped or u > u_max or u < -u_max
    u = min(max(u, -u_max), u_max)
    du = u - u_prev
    if clamped:
        st[L.ST_SAT] += 1.0
    for i in range(nb - 1, 0, -1):
        st[L.ST_DUH + i] = st[L.ST_DUH + i - 1]
    if nb > 0:
        st[L.ST_DUH] = du
    st[L.ST_U] = u
    st[L.ST_PRED] = free1 + prm[L.PRM_G1] * du + prm[L.PRM_C1] * s
    return np.floor(u + 0.5)


@njit(inline="always", cache=True, nogil=True)
def step_body_f64(st, prm, rate_meas_dps, rate_ref_dps):
    """The step itself, inlined where it is called (:func:`gpc_step_f64`, the loops)."""
    p = int(prm[L.PRM_P])
    na1 = int(prm[L.PRM_NA1])
    nb = int(prm[L.PRM_NB])
    mode = int(prm[L.PRM_MODE])
    y, sp, s = measure_f64(st, prm, rate_meas_dps, rate_ref_dps, na1, mode)
    acc = 0.0
    w = y
    free1 = 0.0
    for j in range(p):
        f = free_f64(st, prm, j, na1, nb)
        if j == 0:
            free1 = f
        w = prm[L.PRM_ALPHA] * w + prm[L.PRM_OMA] * sp
        acc += prm[L.PRM_K + j] * (w - f)
    du = acc - prm[L.PRM_KC] * s
    return apply_f64(st, prm, du, s, free1, nb)


@njit("float64(float64[::1], float64[::1], float64, float64)", cache=True, nogil=True)
def gpc_step_f64(st, prm, rate_meas_dps, rate_ref_dps):
    """One control period in float64; returns the code (an integer value)."""
    return step_body_f64(st, prm, rate_meas_dps, rate_ref_dps)


@njit(inline="always", cache=True, nogil=True)
def qp_step_body_f64(st, prm, qs, qp, rate_meas_dps, rate_ref_dps):
    """The constrained step: steps 1-3 as above, the row errors kept for the problem,
    its first move as the increment, steps 4-6 as above."""
    p = int(prm[L.PRM_P])
    na1 = int(prm[L.PRM_NA1])
    nb = int(prm[L.PRM_NB])
    mode = int(prm[L.PRM_MODE])
    y, sp, s = measure_f64(st, prm, rate_meas_dps, rate_ref_dps, na1, mode)
    if sp != qs[Q.QS_SP]:  # a new set-point: the envelope follows this step
        qs[Q.QS_STEP] = sp - y
        qs[Q.QS_SP] = sp
    w = y
    free1 = 0.0
    for j in range(p):
        f = free_f64(st, prm, j, na1, nb)
        if j == 0:
            free1 = f
        w = prm[L.PRM_ALPHA] * w + prm[L.PRM_OMA] * sp
        corr = qp[Q.QP_EPS + j] * s
        qs[Q.QS_RC + j] = (w - f) - corr
        qs[Q.QS_FC + j] = f + corr
    n_iter = int(qp[Q.QP_N])
    du = qp_first_move_f64(qs, qp, p, n_iter, st[L.ST_U], prm[L.PRM_DU_MAX], prm[L.PRM_U_MAX], sp)
    return apply_f64(st, prm, du, s, free1, nb)


@njit(
    "float64(float64[::1], float64[::1], float64[::1], float64[::1], float64, float64)",
    cache=True,
    nogil=True,
)
def gpc_qp_step_f64(st, prm, qs, qp, rate_meas_dps, rate_ref_dps):
    """One control period of the constrained controller in float64: the clamp step's
    arrays ``st``, ``prm`` and the problem's ``qs``, ``qp`` (:mod:`firmware.qp_layout`)."""
    return qp_step_body_f64(st, prm, qs, qp, rate_meas_dps, rate_ref_dps)


def new_state() -> np.ndarray:
    """A zeroed reference state array."""
    return np.zeros(L.ST_SIZE)
