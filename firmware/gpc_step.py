"""The GPC step as the DSP28335 runs it in fixed point: int32 values, int64 products,
no float.

``gpc_step(st, prm, rate_meas, rate_ref) -> code`` is :func:`gpcemu_firmware.gpc_core.step_body`
compiled on int32 arrays: the same text as the float64 reference
(``gpcemu_firmware.gpc_step_f64``) and the single-precision firmware
(``gpcemu_firmware.gpc_step_f32``), on the same layout (:mod:`gpcemu_firmware.layout`); the formats
are described there. The constrained step (:func:`qp_step_body`) is this firmware's
own, over :mod:`gpcemu_firmware.qp_solve`.

The step allocates nothing, calls nothing but inlined primitives and touches no
floating point; ``tests/firmware/test_gpc_step_ir.py`` proves it from the compiled code.
"""

from __future__ import annotations

from functools import cache

import numpy as np

from gpcemu_firmware import layout as L
from gpcemu_firmware import qp_layout as Q
from gpcemu_firmware.gpc_core import apply, free, measure, step_body
from gpcemu_firmware.jit import inline, kernel, kernel_on_first_use
from gpcemu_firmware.qmath import mac, narrow32, rshift_round
from gpcemu_firmware.qp_solve import qp_first_move

__all__ = ["gpc_qp_step", "gpc_step", "qp_step_body", "shaped_step", "step_body", "step_for"]

STEP_SIGNATURE = "int32(int32[::1], int32[::1], int32, int32)"
QP_STEP_SIGNATURE = "int32(int32[::1], int32[::1], int32[::1], int32[::1], int32, int32)"


@inline()
def qp_step_body(st, prm, qs, qp, rate_meas, rate_ref, p, na1, nb, mode, n_iter):
    """The constrained step (``gpcemu_firmware.qp_solve_float.qp_step_body_float``): steps 1-3 as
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


@kernel_on_first_use(QP_STEP_SIGNATURE)
def gpc_qp_step(st, prm, qs, qp, rate_meas, rate_ref):
    """One control period of the constrained controller: the clamp step's arrays and the
    problem's (:mod:`gpcemu_firmware.qp_layout`); the shape is read from ``prm``."""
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


@kernel_on_first_use(STEP_SIGNATURE)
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

    @kernel(STEP_SIGNATURE)
    def gpc_step_shaped(st, prm, rate_meas, rate_ref):
        return step_body(st, prm, rate_meas, rate_ref, P, NA1, NB, MODE)

    return gpc_step_shaped


def step_for(prm: np.ndarray):
    """The shaped step of a parameter array's shape."""
    return shaped_step(
        int(prm[L.PRM_P]), int(prm[L.PRM_NA1]), int(prm[L.PRM_NB]), int(prm[L.PRM_MODE])
    )
