"""The single-precision firmware against the float64 reference, one step from the same
state: an a priori bound from the operations' count and their rounding, ``u = 2^-24``
each (round to nearest), and the parameters' own rounding to single.

Each computed value carries a bound of its distance from the exact value of the same
expression; an operation ``x o y`` adds ``u`` times its result's magnitude to the
bounds it inherits (Higham, *Accuracy and Stability of Numerical Algorithms*, ch. 3:
a sum of ``n`` products computed in order is within ``gamma_n = n u / (1 - n u)``
times the sum of the terms' magnitudes). The magnitudes are taken at the limits the
step clamps to: rates at the gyro's full scale, increments at ``du_max``, codes at
``u_max``, the correction at ``controller.error_limit_dps``. The clamps are 1-Lipschitz,
so they carry a bound through unchanged. Subnormal results flushed to zero lose at most
``2^-126`` each, far below every term here (counted as one more ``u`` of nothing).
"""

from __future__ import annotations

import numpy as np

from gpcemu.core.design.gpc import GpcDesign
from gpcemu.core.design.spec import FirmwareSpec
from gpcemu_firmware import layout as L

U32 = 2.0**-24
"""The unit roundoff of single precision, round to nearest."""


def gamma(n: int) -> float:
    """``n u / (1 - n u)``: the bound of ``n`` roundings in a row, relative."""
    return n * U32 / (1.0 - n * U32)


def step_bound(d: GpcDesign, fw: FirmwareSpec) -> dict[str, float]:
    """Largest difference of the internal code ``u`` per step, float32 firmware against
    the float64 reference from the same state and inputs; ``code`` bounds the written
    integer (each rounds ``u``: ``floor(bound) + 1``); ``magnitude`` is the largest
    intermediate the bound assumes (the row sum's terms at the limits)."""
    u_max, du_max = fw.u_max_code, fw.du_max_code
    y_max, e_max = fw.rate_fullscale_dps, fw.error_limit_dps
    s_max = fw.correction_bound_dps(d.correction)
    m = d.na1 + d.nb
    f_abs = np.abs(d.F).sum(1) * y_max + np.abs(d.H).sum(1) * du_max  # sum of |terms|
    df = gamma(m + 1) * f_abs  # each term: its parameter, its product, m - 1 sums
    dw = np.zeros(d.p)
    prev = 0.0
    for j in range(d.p):  # w_j = a w_{j-1} + (1 - a) SP: |a w| + |(1 - a) SP| <= y_max
        prev = abs(d.alpha) * prev + gamma(3) * y_max
        dw[j] = prev
    d_abs = y_max + f_abs
    dd = dw + df + U32 * d_abs  # w_j - f_j
    k = np.abs(d.k)
    dacc = float(np.sum(k * dd)) + gamma(d.p + 1) * float(np.sum(k * d_abs))
    # e = y - pred rounds once (|e| <= e_max: u e_max); E = E + e rounds once more, its
    # operands up to e_max each (|E + e| <= 2 e_max: 2u e_max): 3u e_max in all
    ds = 3.0 * U32 * e_max
    kc = abs(d.kc)
    acc_abs = float(np.sum(k * d_abs))
    ddu = dacc + kc * ds + gamma(2) * kc * s_max + U32 * (acc_abs + kc * s_max)
    du = ddu + U32 * (u_max + du_max)  # u = u_prev + du, rounded
    return {"u_code": du, "code": float(np.floor(du) + 1.0), "magnitude": acc_abs + kc * s_max}


def running_bound(st: np.ndarray, prm: np.ndarray, y: float, sp: float) -> float:
    """The same bound for one step from the state ``st`` (float64 values, the float32
    firmware's state) with the inputs ``y``, ``sp`` (singles): each operation's ``u``
    times the magnitude of its exact result on these values (Wilkinson's running error
    bound, first order), not at the limits. At most :func:`step_bound`'s ``u_code``."""
    p, na1, nb, mode = (int(prm[k]) for k in (L.PRM_P, L.PRM_NA1, L.PRM_NB, L.PRM_MODE))
    u = U32

    def par(i: int) -> tuple[float, float]:  # a parameter and its rounding to single
        v = float(prm[i])
        return v, u * abs(v)

    def mul(a, b):  # (value, bound) x (value, bound)
        z = a[0] * b[0]
        return z, abs(b[0]) * a[1] + abs(a[0]) * b[1] + u * abs(z)

    def add(a, b, sign=1.0):
        z = a[0] + sign * b[0]
        return z, a[1] + b[1] + u * abs(z)

    def sat(a, hi):
        return min(max(a[0], -hi), hi), a[1]

    y_max, e_max = float(prm[L.PRM_RATE_MAX]), float(prm[L.PRM_E_MAX])
    yv, spv = sat((y, 0.0), y_max), sat((sp, 0.0), y_max)
    yh = [yv] + [(float(st[L.ST_YH + i]), 0.0) for i in range(na1 - 1)]
    duh = [(float(st[L.ST_DUH + i]), 0.0) for i in range(nb)]
    e = sat(add(yv, (float(st[L.ST_PRED]), 0.0), -1.0), e_max)
    big_e = sat(add((float(st[L.ST_E]), 0.0), e), e_max)
    s = {L.MODE_NONE: (0.0, 0.0), L.MODE_ERROR: e, L.MODE_INTEGRAL: big_e}[mode]
    acc, w = (0.0, 0.0), yv
    for j in range(p):
        f = (0.0, 0.0)
        for i in range(na1):
            f = add(f, mul(par(L.PRM_F + j * L.NA1_MAX + i), yh[i]))
        for i in range(nb):
            f = add(f, mul(par(L.PRM_H + j * L.NB_MAX + i), duh[i]))
        w = add(mul(par(L.PRM_ALPHA), w), mul(par(L.PRM_OMA), spv))
        acc = add(acc, mul(par(L.PRM_K + j), add(w, f, -1.0)))
    du = add(acc, mul(par(L.PRM_KC), s), -1.0)
    du = sat(du, float(prm[L.PRM_DU_MAX]))
    uu = sat(add((float(st[L.ST_U]), 0.0), du), float(prm[L.PRM_U_MAX]))
    return uu[1] * (1.0 + 1e-6)  # the second-order terms, far below this
