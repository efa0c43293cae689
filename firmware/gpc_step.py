"""The GPC step as the DSP28335 runs it: int32 values, int64 products, no float.

``gpc_step(st, prm, rate_meas, rate_ref) -> code`` mirrors the float64 reference
(``firmware.gpc_step_f64``) line for line on the same layout (:mod:`firmware.layout`).
Formats (fixed by the quantiser, ``host_tools.design.quantize``, and carried in ``prm`` as
shifts): rates in the rate format QY, the row errors ``w_j - f_j`` in the coarser
row-error format QE, codes in the code format QU, each constant in its own Q format.
The free response of each row stays a 64-bit value in QY; only its first row, which
the one-step prediction uses, is stored in 32 bits. Every narrowing to 32 bits either
saturates (counted in ``st[ST_OVF]``) or is proved in range by the quantiser's range
analysis.

The step allocates nothing, calls nothing but inlined primitives and touches no
floating point; ``tests/firmware/test_gpc_step_ir.py`` proves it from the compiled code.
"""

from __future__ import annotations

from functools import cache

import numpy as np
from numba import njit

from firmware import layout as L
from firmware import qp_layout as Q
from firmware.qmath import mac, narrow32, round_to_int, rshift_round, sat
from firmware.qp_solve import qp_first_move

STEP_SIGNATURE = "int32(int32[::1], int32[::1], int32, int32)"
QP_STEP_SIGNATURE = "int32(int32[::1], int32[::1], int32[::1], int32[::1], int32, int32)"


@njit(inline="always", cache=True, nogil=True)
def measure(st, prm, rate_meas, rate_ref, na1, mode):
    """Steps 1-2 (``firmware.gpc_step_f64``): ``(y, SP, s, ovf)``, QY."""
    y_max = np.int64(prm[L.PRM_RATE_MAX])
    e_max = np.int64(prm[L.PRM_E_MAX])
    y = sat(np.int64(rate_meas), y_max, -y_max)
    sp = sat(np.int64(rate_ref), y_max, -y_max)
    for i in range(na1 - 1, 0, -1):
        st[L.ST_YH + i] = st[L.ST_YH + i - 1]
    st[L.ST_YH] = y
    e, ovf = narrow32(y - st[L.ST_PRED], 0)
    e = sat(e, e_max, -e_max)
    big_e, ovf = narrow32(st[L.ST_E] + e, ovf)
    big_e = sat(big_e, e_max, -e_max)
    st[L.ST_ERR] = e
    st[L.ST_E] = big_e
    s = np.int64(0)
    if mode == L.MODE_ERROR:
        s = e
    elif mode == L.MODE_INTEGRAL:
        s = big_e
    st[L.ST_CORR] = s
    return y, sp, s, ovf


@njit(inline="always", cache=True, nogil=True)
def free(st, prm, j, na1, nb):
    """Row ``j`` of the free response, ``F_j yhist + H_j duhist``: QY, 64-bit."""
    acc_f = np.int64(0)  # F_j . yhist, Q(F + QY)
    for i in range(na1):
        acc_f = mac(acc_f, np.int64(prm[L.PRM_F + j * L.NA1_MAX + i]), np.int64(st[L.ST_YH + i]))
    acc_h = np.int64(0)  # H_j . duhist, Q(H + QU)
    for i in range(nb):
        acc_h = mac(acc_h, np.int64(prm[L.PRM_H + j * L.NB_MAX + i]), np.int64(st[L.ST_DUH + i]))
    return rshift_round(acc_f, prm[L.PRM_SH_F]) + rshift_round(acc_h, prm[L.PRM_SH_H])


@njit(inline="always", cache=True, nogil=True)
def apply(st, prm, du, s, free1, nb, ovf):
    """Steps 4 (the clamp), 5 and 6 for the increment ``du`` (QU): returns the code."""
    du_max = np.int64(prm[L.PRM_DU_MAX])
    u_max = np.int64(prm[L.PRM_U_MAX])
    u_prev = np.int64(st[L.ST_U])
    clamped = du > du_max or du < -du_max
    du = sat(du, du_max, -du_max)
    u = u_prev + du  # |u_prev| + |du| < 2^31: quantiser's check
    clamped = clamped or u > u_max or u < -u_max
    u = sat(u, u_max, -u_max)
    du = u - u_prev
    if clamped:
        st[L.ST_SAT] += 1
    for i in range(nb - 1, 0, -1):
        st[L.ST_DUH + i] = st[L.ST_DUH + i - 1]
    if nb > 0:
        st[L.ST_DUH] = du
    st[L.ST_U] = u
    pred, ovf = narrow32(
        free1
        + rshift_round(np.int64(prm[L.PRM_G1]) * du, prm[L.PRM_SH_G1])
        + rshift_round(np.int64(prm[L.PRM_C1]) * s, prm[L.PRM_SH_C1]),
        ovf,
    )
    st[L.ST_PRED] = pred
    st[L.ST_OVF] += ovf
    return np.int32(round_to_int(u, prm[L.PRM_SH_CODE]))


@njit(inline="always", cache=True, nogil=True)
def step_body(st, prm, rate_meas, rate_ref, p, na1, nb, mode):
    """The step itself, inlined where it is called: by :func:`gpc_step` with the shape
    read from ``prm``, by a shaped step with the shape as constants, by the loops."""
    y, sp, s, ovf = measure(st, prm, rate_meas, rate_ref, na1, mode)
    sh_a = prm[L.PRM_SH_ALPHA]
    sh_e = prm[L.PRM_SH_ERR]
    alpha = np.int64(prm[L.PRM_ALPHA])
    oma = np.int64(prm[L.PRM_OMA])
    acc = np.int64(0)  # k . (W - Y^t), Q(K + QE)
    w = y  # w_0 = y(t), QY
    free1 = np.int64(0)
    for j in range(p):
        f = free(st, prm, j, na1, nb)  # QY, 64-bit
        if j == 0:
            free1, ovf = narrow32(f, ovf)
        w = rshift_round(mac(alpha * w, oma, sp), sh_a)
        err, ovf = narrow32(rshift_round(w - f, sh_e), ovf)  # QE
        acc = mac(acc, np.int64(prm[L.PRM_K + j]), err)
    du = rshift_round(acc, prm[L.PRM_SH_K]) - rshift_round(
        np.int64(prm[L.PRM_KC]) * s, prm[L.PRM_SH_KC]
    )
    return apply(st, prm, du, s, free1, nb, ovf)


@njit(inline="always", cache=True, nogil=True)
def qp_step_body(st, prm, qs, qp, rate_meas, rate_ref, p, na1, nb, mode, n_iter):
    """The constrained step (``firmware.gpc_step_f64.qp_step_body_f64``): steps 1-3 as
    :func:`step_body`, the row errors kept for the problem, its first move as the
    increment, steps 4-6 as :func:`step_body`."""
    y, sp, s, ovf = measure(st, prm, rate_meas, rate_ref, na1, mode)
    if sp != qs[Q.QS_SP]:  # a new set-point: the envelope follows this step
        step, ovf = narrow32(sp - y, ovf)
        qs[Q.QS_STEP] = step
        qs[Q.QS_SP] = sp
    sh_a = prm[L.PRM_SH_ALPHA]
    sh_e = prm[L.PRM_SH_ERR]
    sh_eps = qp[Q.QP_SH_EPS]
    alpha = np.int64(prm[L.PRM_ALPHA])
    oma = np.int64(prm[L.PRM_OMA])
    w = y  # w_0 = y(t), QY
    free1 = np.int64(0)
    for j in range(p):
        f = free(st, prm, j, na1, nb)  # QY, 64-bit
        if j == 0:
            free1, ovf = narrow32(f, ovf)
        w = rshift_round(mac(alpha * w, oma, sp), sh_a)
        corr = rshift_round(np.int64(qp[Q.QP_EPS + j]) * s, sh_eps)  # QE
        rc, ovf = narrow32(rshift_round(w - f, sh_e) - corr, ovf)
        fc, ovf = narrow32(rshift_round(f, sh_e) + corr, ovf)
        qs[Q.QS_RC + j] = rc
        qs[Q.QS_FC + j] = fc
    du, ovf = qp_first_move(
        qs,
        qp,
        p,
        n_iter,
        np.int64(st[L.ST_U]),
        np.int64(prm[L.PRM_DU_MAX]),
        np.int64(prm[L.PRM_U_MAX]),
        sp,
        ovf,
    )
    return apply(st, prm, du, s, free1, nb, ovf)


@njit(QP_STEP_SIGNATURE, cache=True, nogil=True)
def gpc_qp_step(st, prm, qs, qp, rate_meas, rate_ref):
    """One control period of the constrained controller: the clamp step's arrays and the
    problem's (:mod:`firmware.qp_layout`); the shape is read from ``prm``."""
    return qp_step_body(
        st,
        prm,
        qs,
        qp,
        rate_meas,
        rate_ref,
        prm[L.PRM_P],
        prm[L.PRM_NA1],
        prm[L.PRM_NB],
        prm[L.PRM_MODE],
        qp[Q.QP_N],
    )


@njit(STEP_SIGNATURE, cache=True, nogil=True)
def gpc_step(st, prm, rate_meas, rate_ref):
    """One control period: measured rate and set-point in QY; returns the integer code.
    The shape (horizon, orders, correction mode) is read from ``prm``."""
    return step_body(
        st, prm, rate_meas, rate_ref, prm[L.PRM_P], prm[L.PRM_NA1], prm[L.PRM_NB], prm[L.PRM_MODE]
    )


@cache
def shaped_step(p: int, na1: int, nb: int, mode: int):
    """The step compiled for one shape: ``p``, ``na1`` (na + 1), ``nb`` and ``mode`` are
    compile-time constants, so the row loops unroll; the parameters stay data, so one
    compiled step serves every tuning of its shape. Same signature and result as
    :func:`gpc_step` on a ``prm`` of that shape (the caller's to ensure:
    :func:`step_for`). Cached on disk per shape like every kernel."""
    if not (1 <= p <= L.P_MAX and 1 <= na1 <= L.NA1_MAX and 0 <= nb <= L.NB_MAX):
        raise ValueError(f"step shape p={p}, na1={na1}, nb={nb} (allowed: within the layout)")
    P, NA1, NB, MODE = p, na1, nb, mode

    @njit(STEP_SIGNATURE, cache=True, nogil=True)
    def gpc_step_shaped(st, prm, rate_meas, rate_ref):
        return step_body(st, prm, rate_meas, rate_ref, P, NA1, NB, MODE)

    return gpc_step_shaped


def step_for(prm: np.ndarray):
    """The shaped step of a parameter array's shape."""
    return shaped_step(
        int(prm[L.PRM_P]), int(prm[L.PRM_NA1]), int(prm[L.PRM_NB]), int(prm[L.PRM_MODE])
    )
