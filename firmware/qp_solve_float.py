"""The constrained step's solver in floating point, written once over its arithmetic
(:mod:`gpcemu_firmware.arith`): compiled on float64 arrays it is the reference, on float32 the
C28x FPU firmware's. It is the accelerated dual gradient projection (GPAD; Patrinos and
Bemporad, IEEE TAC 2014) with a fixed iteration count.

The problem and its arrays are described in :mod:`gpcemu_firmware.qp_layout`. Each scaled row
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

Every operation is a primitive of :mod:`gpcemu_firmware.arith` (float64: plain IEEE double;
float32: single, every result flushed), every constant a typed zero of the arrays' type.
The fixed-point solver (:mod:`gpcemu_firmware.qp_solve`) is this, line for line.
"""

from __future__ import annotations

from gpcemu_firmware import layout as L
from gpcemu_firmware import qp_layout as Q
from gpcemu_firmware.arith import add, mul, sat, sub, word
from gpcemu_firmware.gpc_core import apply, free, measure
from gpcemu_firmware.jit import inline
from gpcemu_firmware.layout import P_MAX

_inline = inline()


@_inline
def bounds_float(qs, qp, p, u_prev, du_max, u_max, sp):
    """Each row's multiplier bounds and step-scaled bounds for this period."""
    zero = word(0, qs)
    step = qs[Q.QS_STEP]
    env = qp[Q.QP_ENV] != zero
    rlim = qp[Q.QP_RLIM]
    edge = add(sp, mul(qp[Q.QP_PCT], step))
    hi_on = (env and step > zero) or rlim > zero
    lo_on = (env and step < zero) or rlim > zero
    hi = edge if env and step > zero else rlim
    lo = edge if env and step < zero else -rlim
    if rlim > zero:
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
        qs[Q.QS_TH + r] = mul(s, mul(sa, du_max))
        qs[Q.QS_TL + r] = mul(s, mul(sa, -du_max))
        r = Q.G_U * P_MAX + i
        qs[Q.QS_TH + r] = mul(s, mul(sc, sub(u_max, u_prev)))
        qs[Q.QS_TL + r] = mul(s, mul(sc, sub(-u_max, u_prev)))
        r = Q.G_Y * P_MAX + i
        th = mul(s, mul(sm, sub(hi, fc))) if hi_on else zero
        tl = mul(s, mul(sm, sub(lo, fc))) if lo_on else zero
        qs[Q.QS_TH + r] = th if hi_on else tl  # a side that is off: the other's
        qs[Q.QS_TL + r] = tl if lo_on else th
        for g in range(Q.G_Y):
            qs[Q.QS_UBH + g * P_MAX + i] = ub_hard
            qs[Q.QS_UBL + g * P_MAX + i] = ub_hard
        soft = qp[Q.QP_UB_SOFT + i]
        qs[Q.QS_UBH + r] = soft if hi_on else zero
        qs[Q.QS_UBL + r] = soft if lo_on else zero


@_inline
def moves_float(qs, qp, p, at, rows):
    """``z = z_u - H^-1 A' y`` for the multipliers at ``qs[at:]``, into ``qs[QS_Z:]``
    (the first ``rows`` moves)."""
    tail = word(0, qs)  # sum over k >= i of S_u,k y_u,k
    for i in range(p - 1, -1, -1):
        tail = add(tail, mul(qp[Q.QP_SC + i], qs[at + Q.G_U * P_MAX + i]))
        v = add(tail, mul(qp[Q.QP_SA + i], qs[at + Q.G_DU * P_MAX + i]))
        for j in range(i, p):
            v = add(v, mul(qp[Q.QP_GS + j * P_MAX + i], qs[at + Q.G_Y * P_MAX + j]))
        qs[Q.QS_V + i] = v
    for i in range(rows):
        z = qs[Q.QS_ZU + i]
        for j in range(p):
            z = sub(z, mul(qp[Q.QP_HINV + i * P_MAX + j], qs[Q.QS_V + j]))
        qs[Q.QS_Z + i] = z


@_inline
def prox_float(qs, r, a, step):
    """Row ``r``'s proximal ascent step from the extrapolated point, ``a`` its scaled
    row times the moves: ``v = w + step a``, ``y = clip(v - clip(v, tl, th), box)``."""
    v = add(qs[Q.QS_W + r], mul(step, a))
    y = sub(v, sat(v, qs[Q.QS_TH + r], qs[Q.QS_TL + r]))
    y = sat(y, qs[Q.QS_UBH + r], -qs[Q.QS_UBL + r])
    qs[Q.QS_YP + r] = qs[Q.QS_Y + r]
    qs[Q.QS_Y + r] = y


@_inline
def qp_first_move_float(qs, qp, p, n_iter, u_prev, du_max, u_max, sp):
    """The first move of the constrained problem after ``n_iter`` iterations (code)."""
    zero = word(0, qs)
    for i in range(p):
        zu = zero
        for j in range(p):
            zu = add(zu, mul(qp[Q.QP_KF + i * P_MAX + j], qs[Q.QS_RC + j]))
        qs[Q.QS_ZU + i] = zu
    bounds_float(qs, qp, p, u_prev, du_max, u_max, sp)
    for r in range(Q.GROUPS):  # warm start: the last plan's multipliers, one move on
        for i in range(p):
            y = qs[Q.QS_Y + r * P_MAX + i + 1] if i < p - 1 else zero
            qs[Q.QS_Y + r * P_MAX + i] = y
            qs[Q.QS_YP + r * P_MAX + i] = y
            qs[Q.QS_W + r * P_MAX + i] = y
    step = qp[Q.QP_STEP]
    for k in range(n_iter):
        moves_float(qs, qp, p, Q.QS_W, p)
        cum = zero
        for i in range(p):
            z = qs[Q.QS_Z + i]
            cum = add(cum, z)
            gz = zero
            for j in range(i + 1):
                gz = add(gz, mul(qp[Q.QP_GS + i * P_MAX + j], qs[Q.QS_Z + j]))
            r = Q.G_DU * P_MAX + i
            prox_float(qs, r, mul(qp[Q.QP_SA + i], z), step)
            r = Q.G_U * P_MAX + i
            prox_float(qs, r, mul(qp[Q.QP_SC + i], cum), step)
            r = Q.G_Y * P_MAX + i
            prox_float(qs, r, gz, step)
        beta = qp[Q.QP_BETA + k]
        for r in range(Q.GROUPS):
            for i in range(p):
                y = qs[Q.QS_Y + r * P_MAX + i]
                qs[Q.QS_W + r * P_MAX + i] = add(y, mul(beta, sub(y, qs[Q.QS_YP + r * P_MAX + i])))
    moves_float(qs, qp, p, Q.QS_Y, 1)
    return qs[Q.QS_Z]


@_inline
def qp_step_shaped_float(st, prm, qs, qp, rate_meas, rate_ref, p, na1, nb, mode, n_iter):
    """The constrained step in floating point: steps 1-3 of :mod:`gpcemu_firmware.gpc_core`,
    the row errors kept for the problem, its first move as the increment, steps 4-6; the
    shape and the iteration count as arguments (constants where a loop knows them, as
    ``gpcemu_firmware.gpc_step.qp_step_body`` takes them)."""
    y, sp, s, _ = measure(st, prm, rate_meas, rate_ref, na1, mode)
    if sp != qs[Q.QS_SP]:  # a new set-point: the envelope follows this step
        qs[Q.QS_STEP] = sub(sp, y)
        qs[Q.QS_SP] = sp
    w = y
    free1 = word(0, prm)
    for j in range(p):
        f = free(st, prm, j, na1, nb)
        if j == 0:
            free1 = f
        w = add(mul(prm[L.PRM_ALPHA], w), mul(prm[L.PRM_OMA], sp))
        corr = mul(qp[Q.QP_EPS + j], s)
        qs[Q.QS_RC + j] = sub(sub(w, f), corr)
        qs[Q.QS_FC + j] = add(f, corr)
    du = qp_first_move_float(qs, qp, p, n_iter, st[L.ST_U], prm[L.PRM_DU_MAX], prm[L.PRM_U_MAX], sp)
    return apply(st, prm, du, s, free1, nb, 0)


@_inline
def qp_step_body_float(st, prm, qs, qp, rate_meas, rate_ref):
    """:func:`qp_step_shaped_float` with the shape and the iteration count read from the
    arrays (the float64 and float32 entry points)."""
    return qp_step_shaped_float(
        st,
        prm,
        qs,
        qp,
        rate_meas,
        rate_ref,
        int(prm[L.PRM_P]),
        int(prm[L.PRM_NA1]),
        int(prm[L.PRM_NB]),
        int(prm[L.PRM_MODE]),
        int(qp[Q.QP_N]),
    )
