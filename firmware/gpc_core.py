"""The GPC step written once over its arithmetic (:mod:`gpcemu_firmware.arith`): compiled on
int32 arrays it is the Q-format firmware (:mod:`gpcemu_firmware.gpc_step`), on float64 arrays
the reference (:mod:`gpcemu_firmware.gpc_step_f64`), on float32 arrays the C28x FPU firmware
(:mod:`gpcemu_firmware.gpc_step_f32`). Per call, with ``y`` the measured rate and ``SP`` the
set-point:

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
6. the code written to the FPGA is ``u`` rounded to an integer (:func:`arith.code`).

Formats (fixed point): rates in QY, row errors ``w_j - f_j`` in the coarser QE, codes
in QU, each constant in its own format; ``prm`` carries the shifts (zero in the float
arrays). The free response of each row stays a 64-bit value in QY; its first row, which
the one-step prediction uses, is stored in 32 bits. Every narrowing to 32 bits either
saturates (counted in ``st[ST_OVF]``) or is proved in range by the quantiser.

The constrained step (``qp_step_body`` in each firmware) replaces step 4's ``du`` by the
first move of the constrained problem; steps 1-3, 5 and 6 are these functions.
"""

from __future__ import annotations

from gpcemu_firmware import layout as L
from gpcemu_firmware.arith import (
    add,
    code,
    entry,
    first_sum,
    join,
    mac,
    mul,
    narrow,
    sat,
    shr,
    sub,
    tally,
    word,
)
from gpcemu_firmware.jit import inline

_inline = inline()


@_inline
def measure(st, prm, rate_meas, rate_ref, na1, mode):
    """Steps 1-2: ``(y, SP, s, ovf)``, rates."""
    y_max = word(prm[L.PRM_RATE_MAX], prm)
    e_max = word(prm[L.PRM_E_MAX], prm)
    y = sat(entry(rate_meas, prm), y_max, -y_max)
    sp = sat(entry(rate_ref, prm), y_max, -y_max)
    for i in range(na1 - 1, 0, -1):
        st[L.ST_YH + i] = st[L.ST_YH + i - 1]
    st[L.ST_YH] = y
    e, ovf = narrow(sub(y, word(st[L.ST_PRED], prm)), 0)
    e = sat(e, e_max, -e_max)
    big_e, ovf = narrow(add(word(st[L.ST_E], prm), e), ovf)
    big_e = sat(big_e, e_max, -e_max)
    st[L.ST_ERR] = e
    st[L.ST_E] = big_e
    s = word(0, prm)
    if mode == L.MODE_ERROR:
        s = e
    elif mode == L.MODE_INTEGRAL:
        s = big_e
    st[L.ST_CORR] = s
    return y, sp, s, ovf


@_inline
def free(st, prm, j, na1, nb):
    """Row ``j`` of the free response, ``F_j yhist + H_j duhist`` (QY, 64-bit)."""
    acc_f = word(0, prm)  # F_j . yhist, Q(F + QY)
    for i in range(na1):
        acc_f = mac(acc_f, word(prm[L.PRM_F + j * L.NA1_MAX + i], prm), word(st[L.ST_YH + i], prm))
    acc_h = first_sum(acc_f)  # H_j . duhist, Q(H + QU)
    for i in range(nb):
        acc_h = mac(acc_h, word(prm[L.PRM_H + j * L.NB_MAX + i], prm), word(st[L.ST_DUH + i], prm))
    return join(acc_f, acc_h, prm[L.PRM_SH_F], prm[L.PRM_SH_H])


@_inline
def apply(st, prm, du, s, free1, nb, ovf):
    """Steps 4 (the clamp), 5 and 6 for the increment ``du`` (QU): returns the code."""
    du_max = word(prm[L.PRM_DU_MAX], prm)
    u_max = word(prm[L.PRM_U_MAX], prm)
    u_prev = word(st[L.ST_U], prm)
    clamped = du > du_max or du < -du_max
    du = sat(du, du_max, -du_max)
    u = add(u_prev, du)  # |u_prev| + |du| < 2^31: quantiser's check
    clamped = clamped or u > u_max or u < -u_max
    u = sat(u, u_max, -u_max)
    du = sub(u, u_prev)
    if clamped:
        tally(st, L.ST_SAT, 1)
    for i in range(nb - 1, 0, -1):
        st[L.ST_DUH + i] = st[L.ST_DUH + i - 1]
    if nb > 0:
        st[L.ST_DUH] = du
    st[L.ST_U] = u
    pred, ovf = narrow(
        add(
            add(free1, shr(mul(word(prm[L.PRM_G1], prm), du), prm[L.PRM_SH_G1])),
            shr(mul(word(prm[L.PRM_C1], prm), s), prm[L.PRM_SH_C1]),
        ),
        ovf,
    )
    st[L.ST_PRED] = pred
    tally(st, L.ST_OVF, ovf)
    return code(u, prm[L.PRM_SH_CODE])


@_inline
def step_body(st, prm, rate_meas, rate_ref, p, na1, nb, mode):
    """The step itself, inlined where it is called: by each firmware's entry point with
    the shape read from ``prm``, by a shaped step with the shape as constants, by the
    loops."""
    y, sp, s, ovf = measure(st, prm, rate_meas, rate_ref, na1, mode)
    sh_a = prm[L.PRM_SH_ALPHA]
    sh_e = prm[L.PRM_SH_ERR]
    alpha = word(prm[L.PRM_ALPHA], prm)
    oma = word(prm[L.PRM_OMA], prm)
    acc = word(0, prm)  # k . (W - Y^t), Q(K + QE)
    w = y  # w_0 = y(t), QY
    free1 = word(0, prm)
    for j in range(p):
        f = free(st, prm, j, na1, nb)  # QY, 64-bit
        if j == 0:
            free1, ovf = narrow(f, ovf)
        w = shr(mac(mul(alpha, w), oma, sp), sh_a)
        err, ovf = narrow(shr(sub(w, f), sh_e), ovf)  # QE
        acc = mac(acc, word(prm[L.PRM_K + j], prm), err)
    du = sub(shr(acc, prm[L.PRM_SH_K]), shr(mul(word(prm[L.PRM_KC], prm), s), prm[L.PRM_SH_KC]))
    return apply(st, prm, du, s, free1, nb, ovf)


@_inline
def step_read_shape(st, prm, rate_meas, rate_ref):
    """:func:`step_body` with the shape read from a floating-point ``prm`` (the float64
    and float32 entry points)."""
    return step_body(
        st,
        prm,
        rate_meas,
        rate_ref,
        int(prm[L.PRM_P]),
        int(prm[L.PRM_NA1]),
        int(prm[L.PRM_NB]),
        int(prm[L.PRM_MODE]),
    )
