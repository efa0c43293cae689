"""The single-precision firmware's arithmetic in plain numpy float32 scalars: slow,
obvious, independent of Numba.

Written from the specification of firmware/gpc_core.py and the float32 column of
firmware/arith.py: every operation is one IEEE single operation (numpy rounds to
nearest even), its result flushed to +0 when subnormal, in the order the
specification writes the sums (left to right, the free response as one running sum).
"""

from __future__ import annotations

import numpy as np

from gpcemu_firmware import layout as L

TINY = np.float32(2.0**-126)
F32 = np.float32


def ftz(x) -> np.float32:
    x = F32(x)
    return F32(0.0) if abs(x) < TINY else x


def mul(a, b) -> np.float32:
    return ftz(F32(a) * F32(b))


def add(a, b) -> np.float32:
    return ftz(F32(a) + F32(b))


def sub(a, b) -> np.float32:
    return ftz(F32(a) - F32(b))


def clamp(x, lo, hi) -> np.float32:
    return lo if x < lo else hi if x > hi else x


def rne(u) -> np.float32:
    """The integer nearest ``u``, ties to even (|u| < 2^22), as a single (an integer:
    no negative zero)."""
    return F32(int(np.rint(F32(u))))


class GoldenF32Gpc:
    """State and parameters as lists of float32 scalars."""

    def __init__(self, prm, flush=ftz):
        self.prm = [F32(v) for v in prm]
        self.st = [F32(0.0)] * L.ST_SIZE
        self.flush = flush

    def shape(self) -> tuple[int, int, int, int]:
        P = self.prm
        return int(P[L.PRM_P]), int(P[L.PRM_NA1]), int(P[L.PRM_NB]), int(P[L.PRM_MODE])

    def measure(self, rate_meas, rate_ref):
        """The inputs, the history, the prediction error and its integral: (y, sp, s)."""
        P, S, fl = self.prm, self.st, self.flush
        _, na1, _, mode = self.shape()
        ymax, emax = P[L.PRM_RATE_MAX], P[L.PRM_E_MAX]
        y = clamp(fl(rate_meas), -ymax, ymax)
        sp = clamp(fl(rate_ref), -ymax, ymax)
        S[L.ST_YH : L.ST_YH + na1] = [y] + S[L.ST_YH : L.ST_YH + na1 - 1]
        e = clamp(fl(y - S[L.ST_PRED]), -emax, emax)
        big_e = clamp(fl(S[L.ST_E] + e), -emax, emax)
        S[L.ST_ERR], S[L.ST_E] = e, big_e
        s = {L.MODE_NONE: F32(0.0), L.MODE_ERROR: e, L.MODE_INTEGRAL: big_e}[mode]
        S[L.ST_CORR] = s
        return y, sp, s

    def free(self, j):
        """Row j of the free response, one running sum."""
        P, S, fl = self.prm, self.st, self.flush
        _, na1, nb, _ = self.shape()
        f = F32(0.0)
        for i in range(na1):
            f = fl(f + fl(P[L.PRM_F + j * L.NA1_MAX + i] * S[L.ST_YH + i]))
        for i in range(nb):
            f = fl(f + fl(P[L.PRM_H + j * L.NB_MAX + i] * S[L.ST_DUH + i]))
        return f

    def finish(self, du, s, free1) -> np.float32:
        """The clamps, the histories, the prediction and the code for the increment."""
        P, S, fl = self.prm, self.st, self.flush
        nb = self.shape()[2]
        du_max, u_max, u_prev = P[L.PRM_DU_MAX], P[L.PRM_U_MAX], S[L.ST_U]
        du_c = clamp(du, -du_max, du_max)
        u_raw = fl(u_prev + du_c)
        u = clamp(u_raw, -u_max, u_max)
        if du != du_c or u != u_raw:
            S[L.ST_SAT] = F32(S[L.ST_SAT] + F32(1.0))
        du = fl(u - u_prev)
        if nb:
            S[L.ST_DUH : L.ST_DUH + nb] = [du] + S[L.ST_DUH : L.ST_DUH + nb - 1]
        S[L.ST_U] = u
        S[L.ST_PRED] = fl(fl(free1 + fl(P[L.PRM_G1] * du)) + fl(P[L.PRM_C1] * s))
        return rne(u)

    def step(self, rate_meas, rate_ref) -> np.float32:
        P, fl = self.prm, self.flush
        p = self.shape()[0]
        y, sp, s = self.measure(rate_meas, rate_ref)
        acc, w, free1 = F32(0.0), y, F32(0.0)
        for j in range(p):
            f = self.free(j)
            if j == 0:
                free1 = f
            w = fl(fl(P[L.PRM_ALPHA] * w) + fl(P[L.PRM_OMA] * sp))
            acc = fl(acc + fl(P[L.PRM_K + j] * fl(w - f)))
        du = fl(acc - fl(P[L.PRM_KC] * s))
        return self.finish(du, s, free1)
