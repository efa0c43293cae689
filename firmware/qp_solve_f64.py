"""The constrained step's solver in float64: the accelerated dual gradient projection
(GPAD; Patrinos and Bemporad, IEEE TAC 2014) with a fixed iteration count.

The problem and its arrays are described in :mod:`firmware.qp_layout`. Each scaled row
``l_i <= a_i z <= u_i`` has one signed multiplier ``y_i``, within ``[-ub_lo, ub_hi]``
(hard rows: the multipliers' bound; a soft row's exact L1 penalty bounds it by
``rho / S_j``; a side that is off: 0). For a point ``w`` the moves that minimise the
Lagrangian are ``z(w) = z_u - H^-1 A' w`` (``z_u = Kf rc``, the unconstrained moves);
the multipliers take a proximal ascent step, ``v = w + step a z(w)`` and
``y = clip(v - clip(v, step l, step u), -ub_lo, ub_hi)`` (the interval's support
function's proximal map, then the box), and the next point is
``y + beta_k (y - y_prev)`` (FISTA's momentum). After ``N`` iterations the first move
``z_0(y_N)`` is returned; ``y_N`` stays in the state (the host reads it for the a
posteriori certificate) and, shifted by one move, starts the next call.

The fixed-point solver (:mod:`firmware.qp_solve`) is this, line for line.
"""

from __future__ import annotations

from numba import njit

from firmware import qp_layout as Q
from firmware.layout import P_MAX


@njit(inline="always", cache=True, nogil=True)
def bounds_f64(qs, qp, p, u_prev, du_max, u_max, sp):
    """Each row's multiplier bounds and step-scaled bounds for this period."""
    step = qs[Q.QS_STEP]
    env = qp[Q.QP_ENV] != 0.0
    rlim = qp[Q.QP_RLIM]
    edge = sp + qp[Q.QP_PCT] * step
    hi_on = (env and step > 0.0) or rlim > 0.0
    lo_on = (env and step < 0.0) or rlim > 0.0
    hi = edge if env and step > 0.0 else rlim
    lo = edge if env and step < 0.0 else -rlim
    if rlim > 0.0:
        hi = min(hi, rlim)
        lo = max(lo, -rlim)
    s = qp[Q.QP_STEP]
    ub_hard = qp[Q.QP_UB_HARD]
    for i in range(p):
        sa = qp[Q.QP_SA + i]
        sc = qp[Q.QP_SC + i]
        sm = qp[Q.QP_SM + i]
        fc = qs[Q.QS_FC + i]
        r = Q.G_DU * P_MAX + i
        qs[Q.QS_TH + r] = s * (sa * du_max)
        qs[Q.QS_TL + r] = s * (sa * -du_max)
        r = Q.G_U * P_MAX + i
        qs[Q.QS_TH + r] = s * (sc * (u_max - u_prev))
        qs[Q.QS_TL + r] = s * (sc * (-u_max - u_prev))
        r = Q.G_Y * P_MAX + i
        th = s * (sm * (hi - fc)) if hi_on else 0.0
        tl = s * (sm * (lo - fc)) if lo_on else 0.0
        qs[Q.QS_TH + r] = th if hi_on else tl  # a side that is off: the other's
        qs[Q.QS_TL + r] = tl if lo_on else th
        for g in range(Q.G_Y):
            qs[Q.QS_UBH + g * P_MAX + i] = ub_hard
            qs[Q.QS_UBL + g * P_MAX + i] = ub_hard
        soft = qp[Q.QP_UB_SOFT + i]
        qs[Q.QS_UBH + r] = soft if hi_on else 0.0
        qs[Q.QS_UBL + r] = soft if lo_on else 0.0


@njit(inline="always", cache=True, nogil=True)
def moves_f64(qs, qp, p, at, rows):
    """``z = z_u - H^-1 A' y`` for the multipliers at ``qs[at:]``, into ``qs[QS_Z:]``
    (the first ``rows`` moves)."""
    tail = 0.0  # sum over k >= i of S_u,k y_u,k
    for i in range(p - 1, -1, -1):
        tail += qp[Q.QP_SC + i] * qs[at + Q.G_U * P_MAX + i]
        v = tail + qp[Q.QP_SA + i] * qs[at + Q.G_DU * P_MAX + i]
        for j in range(i, p):
            v += qp[Q.QP_GS + j * P_MAX + i] * qs[at + Q.G_Y * P_MAX + j]
        qs[Q.QS_V + i] = v
    for i in range(rows):
        z = qs[Q.QS_ZU + i]
        for j in range(p):
            z -= qp[Q.QP_HINV + i * P_MAX + j] * qs[Q.QS_V + j]
        qs[Q.QS_Z + i] = z


@njit(inline="always", cache=True, nogil=True)
def prox_f64(qs, r, a, step):
    """Row ``r``'s proximal ascent step from the extrapolated point, ``a`` its scaled
    row times the moves: ``v = w + step a``, ``y = clip(v - clip(v, tl, th), box)``."""
    v = qs[Q.QS_W + r] + step * a
    y = v - min(max(v, qs[Q.QS_TL + r]), qs[Q.QS_TH + r])
    y = min(max(y, -qs[Q.QS_UBL + r]), qs[Q.QS_UBH + r])
    qs[Q.QS_YP + r] = qs[Q.QS_Y + r]
    qs[Q.QS_Y + r] = y


@njit(inline="always", cache=True, nogil=True)
def qp_first_move_f64(qs, qp, p, n_iter, u_prev, du_max, u_max, sp):
    """The first move of the constrained problem after ``n_iter`` iterations (code)."""
    for i in range(p):
        zu = 0.0
        for j in range(p):
            zu += qp[Q.QP_KF + i * P_MAX + j] * qs[Q.QS_RC + j]
        qs[Q.QS_ZU + i] = zu
    bounds_f64(qs, qp, p, u_prev, du_max, u_max, sp)
    for r in range(Q.GROUPS):  # warm start: the last plan's multipliers, one move on
        for i in range(p):
            y = qs[Q.QS_Y + r * P_MAX + i + 1] if i < p - 1 else 0.0
            qs[Q.QS_Y + r * P_MAX + i] = y
            qs[Q.QS_YP + r * P_MAX + i] = y
            qs[Q.QS_W + r * P_MAX + i] = y
    step = qp[Q.QP_STEP]
    for k in range(n_iter):
        moves_f64(qs, qp, p, Q.QS_W, p)
        cum = 0.0
        for i in range(p):
            z = qs[Q.QS_Z + i]
            cum += z
            gz = 0.0
            for j in range(i + 1):
                gz += qp[Q.QP_GS + i * P_MAX + j] * qs[Q.QS_Z + j]
            r = Q.G_DU * P_MAX + i
            a = qp[Q.QP_SA + i] * z
            prox_f64(qs, r, a, step)
            r = Q.G_U * P_MAX + i
            a = qp[Q.QP_SC + i] * cum
            prox_f64(qs, r, a, step)
            r = Q.G_Y * P_MAX + i
            prox_f64(qs, r, gz, step)
        beta = qp[Q.QP_BETA + k]
        for r in range(Q.GROUPS):
            for i in range(p):
                y = qs[Q.QS_Y + r * P_MAX + i]
                qs[Q.QS_W + r * P_MAX + i] = y + beta * (y - qs[Q.QS_YP + r * P_MAX + i])
    moves_f64(qs, qp, p, Q.QS_Y, 1)
    return qs[Q.QS_Z]
