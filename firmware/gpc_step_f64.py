"""The float64 reference controller: the GPC step in double precision.

It is :func:`firmware.gpc_core.step_body` compiled on float64 arrays (the algorithm is
described there): the same text as the fixed-point firmware (:mod:`firmware.gpc_step`)
and the single-precision one (:mod:`firmware.gpc_step_f32`), with the same parameter
and state layout (:mod:`firmware.layout`), so that all plug into the same loop. The
parameter array is packed on the host (``host_tools.design.pack``).

The constrained step (:func:`gpc_qp_step_f64`) replaces step 4's ``du`` by the first
move of the constrained problem (:mod:`firmware.qp_solve_f64`); steps 1-3, 5 and 6 are
the same functions.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from firmware import layout as L
from firmware import qp_layout as Q
from firmware.gpc_core import apply, free, measure, step_read_shape
from firmware.qp_solve_f64 import qp_first_move_f64


@njit("float64(float64[::1], float64[::1], float64, float64)", cache=True, nogil=True)
def gpc_step_f64(st, prm, rate_meas_dps, rate_ref_dps):
    """One control period in float64; returns the code (an integer value)."""
    return step_read_shape(st, prm, rate_meas_dps, rate_ref_dps)


@njit(inline="always", cache=True, nogil=True)
def qp_step_body_f64(st, prm, qs, qp, rate_meas_dps, rate_ref_dps):
    """The constrained step: steps 1-3 as above, the row errors kept for the problem,
    its first move as the increment, steps 4-6 as above."""
    p = int(prm[L.PRM_P])
    na1 = int(prm[L.PRM_NA1])
    nb = int(prm[L.PRM_NB])
    mode = int(prm[L.PRM_MODE])
    y, sp, s, _ = measure(st, prm, rate_meas_dps, rate_ref_dps, na1, mode)
    if sp != qs[Q.QS_SP]:  # a new set-point: the envelope follows this step
        qs[Q.QS_STEP] = sp - y
        qs[Q.QS_SP] = sp
    w = y
    free1 = 0.0
    for j in range(p):
        f = free(st, prm, j, na1, nb)
        if j == 0:
            free1 = f
        w = prm[L.PRM_ALPHA] * w + prm[L.PRM_OMA] * sp
        corr = qp[Q.QP_EPS + j] * s
        qs[Q.QS_RC + j] = (w - f) - corr
        qs[Q.QS_FC + j] = f + corr
    n_iter = int(qp[Q.QP_N])
    du = qp_first_move_f64(qs, qp, p, n_iter, st[L.ST_U], prm[L.PRM_DU_MAX], prm[L.PRM_U_MAX], sp)
    return apply(st, prm, du, s, free1, nb, 0)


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
