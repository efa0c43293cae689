"""The constrained step's solver in fixed point: :mod:`gpcemu_firmware.qp_solve_float` line for
line, on int32 words with int64 products, no division, no float.

Formats (chosen by ``gpcemu.core.design.quantize_qp``, carried in ``qp`` as shifts):
row errors, the corrected free response and the rate bounds in the clamp step's QE;
moves in QZ; multipliers, the extrapolated point and the step-scaled bounds in QD;
``A' y`` in QV; the scaled rows ``a z`` and bounds in QR. Every narrowing to 32 bits
saturates and is counted (``ovf``, added to the clamp step's ``ST_OVF``); the quantiser
sizes the formats so that none saturates inside the operating range
``controller.qp_range_dps``, and bounds every 64-bit sum below 2^62 for any words.
"""

from __future__ import annotations

import numpy as np

from gpcemu_firmware import qp_layout as Q
from gpcemu_firmware.jit import inline
from gpcemu_firmware.layout import P_MAX
from gpcemu_firmware.qmath import mac, narrow32, rshift_round, sat


@inline()
def bounds(qs, qp, p, u_prev, du_max, u_max, sp, ovf):
    """Each row's multiplier bounds (QD) and step-scaled bounds (QD) for this period;
    ``u_prev``, ``du_max``, ``u_max`` in QU, ``sp`` in QY."""
    step = np.int64(qs[Q.QS_STEP])  # QY
    env = qp[Q.QP_ENV] != 0
    rlim = np.int64(qp[Q.QP_RLIM])  # QE
    sp_e = rshift_round(sp, qp[Q.QP_SH_YE])  # QE
    edge = sp_e + rshift_round(np.int64(qp[Q.QP_PCT]) * step, qp[Q.QP_SH_PCT])
    hi_on = (env and step > 0) or rlim > 0
    lo_on = (env and step < 0) or rlim > 0
    hi = edge if env and step > 0 else rlim
    lo = edge if env and step < 0 else -rlim
    if rlim > 0:
        hi = min(hi, rlim)
        lo = max(lo, -rlim)
    hi, ovf = narrow32(hi, ovf)
    lo, ovf = narrow32(lo, ovf)
    sh_uz = qp[Q.QP_SH_UZ]
    du_z = rshift_round(du_max, sh_uz)  # QZ
    up_z = rshift_round(u_max - u_prev, sh_uz)
    dn_z = rshift_round(-u_max - u_prev, sh_uz)
    sh_sz = qp[Q.QP_SH_SZ]
    sh_sm = qp[Q.QP_SH_SM]
    s = np.int64(qp[Q.QP_STEP])
    sh_st = qp[Q.QP_SH_STEP]
    ub_hard = qp[Q.QP_UB_HARD]
    for i in range(p):
        sa = np.int64(qp[Q.QP_SA + i])
        sc = np.int64(qp[Q.QP_SC + i])
        sm = np.int64(qp[Q.QP_SM + i])
        fc = np.int64(qs[Q.QS_FC + i])
        r = Q.G_DU * P_MAX + i
        b, ovf = narrow32(rshift_round(sa * du_z, sh_sz), ovf)  # QR
        t, ovf = narrow32(rshift_round(s * b, sh_st), ovf)  # QD
        qs[Q.QS_TH + r] = t
        b, ovf = narrow32(rshift_round(sa * -du_z, sh_sz), ovf)
        t, ovf = narrow32(rshift_round(s * b, sh_st), ovf)
        qs[Q.QS_TL + r] = t
        r = Q.G_U * P_MAX + i
        b, ovf = narrow32(rshift_round(sc * up_z, sh_sz), ovf)
        t, ovf = narrow32(rshift_round(s * b, sh_st), ovf)
        qs[Q.QS_TH + r] = t
        b, ovf = narrow32(rshift_round(sc * dn_z, sh_sz), ovf)
        t, ovf = narrow32(rshift_round(s * b, sh_st), ovf)
        qs[Q.QS_TL + r] = t
        r = Q.G_Y * P_MAX + i
        b, ovf = narrow32(rshift_round(sm * (hi - fc), sh_sm) if hi_on else np.int64(0), ovf)
        th, ovf = narrow32(rshift_round(s * b, sh_st), ovf)
        b, ovf = narrow32(rshift_round(sm * (lo - fc), sh_sm) if lo_on else np.int64(0), ovf)
        tl, ovf = narrow32(rshift_round(s * b, sh_st), ovf)
        qs[Q.QS_TH + r] = th if hi_on else tl  # a side that is off: the other's
        qs[Q.QS_TL + r] = tl if lo_on else th
        for g in range(Q.G_Y):
            qs[Q.QS_UBH + g * P_MAX + i] = ub_hard
            qs[Q.QS_UBL + g * P_MAX + i] = ub_hard
        soft = qp[Q.QP_UB_SOFT + i]
        qs[Q.QS_UBH + r] = soft if hi_on else 0
        qs[Q.QS_UBL + r] = soft if lo_on else 0
    return ovf


@inline()
def moves(qs, qp, p, at, rows, ovf):
    """``z = z_u - H^-1 A' y`` (QZ) for the multipliers at ``qs[at:]`` (QD), into
    ``qs[QS_Z:]`` (the first ``rows`` moves); ``A' y`` into ``qs[QS_V:]`` (QV)."""
    sh_sy = qp[Q.QP_SH_SY]
    sh_gsy = qp[Q.QP_SH_GSY]
    tail = np.int64(0)  # sum over k >= i of S_u,k y_u,k, Q(S + QD)
    for i in range(p - 1, -1, -1):
        tail = mac(tail, np.int64(qp[Q.QP_SC + i]), np.int64(qs[at + Q.G_U * P_MAX + i]))
        acc_s = mac(tail, np.int64(qp[Q.QP_SA + i]), np.int64(qs[at + Q.G_DU * P_MAX + i]))
        acc_g = np.int64(0)  # Q(GS + QD)
        for j in range(i, p):
            acc_g = mac(
                acc_g, np.int64(qp[Q.QP_GS + j * P_MAX + i]), np.int64(qs[at + Q.G_Y * P_MAX + j])
            )
        v, ovf = narrow32(rshift_round(acc_s, sh_sy) + rshift_round(acc_g, sh_gsy), ovf)
        qs[Q.QS_V + i] = v
    sh_hi = qp[Q.QP_SH_HI]
    for i in range(rows):
        acc = np.int64(0)  # Q(HINV + QV)
        for j in range(p):
            acc = mac(acc, np.int64(qp[Q.QP_HINV + i * P_MAX + j]), np.int64(qs[Q.QS_V + j]))
        z, ovf = narrow32(np.int64(qs[Q.QS_ZU + i]) - rshift_round(acc, sh_hi), ovf)
        qs[Q.QS_Z + i] = z
    return ovf


@inline()
def prox(qs, r, a, step, sh_step, ovf):
    """Row ``r``'s proximal ascent step from the extrapolated point, ``a`` its scaled
    row times the moves (QR): ``v = w + step a``, ``y = clip(v - clip(v, tl, th), box)``."""
    a, ovf = narrow32(a, ovf)
    v, ovf = narrow32(np.int64(qs[Q.QS_W + r]) + rshift_round(step * a, sh_step), ovf)
    y = v - sat(v, np.int64(qs[Q.QS_TH + r]), np.int64(qs[Q.QS_TL + r]))
    y = sat(y, np.int64(qs[Q.QS_UBH + r]), -np.int64(qs[Q.QS_UBL + r]))
    qs[Q.QS_YP + r] = qs[Q.QS_Y + r]
    qs[Q.QS_Y + r] = y
    return ovf


@inline()
def qp_first_move(qs, qp, p, n_iter, u_prev, du_max, u_max, sp, ovf):
    """The first move of the constrained problem after ``n_iter`` iterations (``N``, a
    compile-time constant where the caller knows it), QU: ``(du, ovf)``."""
    sh_kf = qp[Q.QP_SH_KF]
    for i in range(p):
        acc = np.int64(0)  # Q(KF + QE)
        for j in range(p):
            acc = mac(acc, np.int64(qp[Q.QP_KF + i * P_MAX + j]), np.int64(qs[Q.QS_RC + j]))
        zu, ovf = narrow32(rshift_round(acc, sh_kf), ovf)
        qs[Q.QS_ZU + i] = zu
    ovf = bounds(qs, qp, p, u_prev, du_max, u_max, sp, ovf)
    for r in range(Q.GROUPS):  # warm start: the last plan's multipliers, one move on
        for i in range(p):
            y = qs[Q.QS_Y + r * P_MAX + i + 1] if i < p - 1 else 0
            qs[Q.QS_Y + r * P_MAX + i] = y
            qs[Q.QS_YP + r * P_MAX + i] = y
            qs[Q.QS_W + r * P_MAX + i] = y
    step = np.int64(qp[Q.QP_STEP])
    sh_sz = qp[Q.QP_SH_SZ]
    sh_gsz = qp[Q.QP_SH_GSZ]
    sh_step = qp[Q.QP_SH_STEP]
    sh_beta = qp[Q.QP_SH_BETA]
    for k in range(n_iter):
        ovf = moves(qs, qp, p, Q.QS_W, p, ovf)
        cum = np.int64(0)  # QZ
        for i in range(p):
            z = np.int64(qs[Q.QS_Z + i])
            cum, ovf = narrow32(cum + z, ovf)
            acc_g = np.int64(0)  # Q(GS + QZ)
            for j in range(i + 1):
                acc_g = mac(acc_g, np.int64(qp[Q.QP_GS + i * P_MAX + j]), np.int64(qs[Q.QS_Z + j]))
            r = Q.G_DU * P_MAX + i
            a = rshift_round(np.int64(qp[Q.QP_SA + i]) * z, sh_sz)
            ovf = prox(qs, r, a, step, sh_step, ovf)
            r = Q.G_U * P_MAX + i
            a = rshift_round(np.int64(qp[Q.QP_SC + i]) * cum, sh_sz)
            ovf = prox(qs, r, a, step, sh_step, ovf)
            r = Q.G_Y * P_MAX + i
            ovf = prox(qs, r, rshift_round(acc_g, sh_gsz), step, sh_step, ovf)
        beta = np.int64(qp[Q.QP_BETA + k])
        for r in range(Q.GROUPS):
            for i in range(p):
                y = np.int64(qs[Q.QS_Y + r * P_MAX + i])
                w, ovf = narrow32(
                    y + rshift_round(beta * (y - qs[Q.QS_YP + r * P_MAX + i]), sh_beta), ovf
                )
                qs[Q.QS_W + r * P_MAX + i] = w
    ovf = moves(qs, qp, p, Q.QS_Y, 1, ovf)
    return np.int64(qs[Q.QS_Z]) << qp[Q.QP_SH_ZU], ovf
