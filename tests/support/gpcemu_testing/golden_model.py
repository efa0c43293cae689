"""The firmware's arithmetic in plain Python ints: slow, obvious, independent.

Written from the specification in firmware/gpc_step.py's docstring and the one-line
definitions of firmware/qmath.py, without numpy or Numba: Python's ints never
overflow and ``>>`` floors, so every narrowing and rounding here is explicit.
"""

from __future__ import annotations

from gpcemu_firmware import layout as L

LO, HI = -(1 << 31), (1 << 31) - 1


def clamp(x: int, lo: int, hi: int) -> int:
    return lo if x < lo else hi if x > hi else x


def round_shift(x: int, s: int) -> int:
    """x / 2^s rounded to nearest, halves toward +infinity."""
    return (x + (1 << s) // 2) >> s


class GoldenGpc:
    """State and parameters as Python lists of ints."""

    def __init__(self, prm):
        self.prm = [int(v) for v in prm]
        self.st = [0] * L.ST_SIZE

    def narrow(self, x: int) -> int:
        y = clamp(x, LO, HI)
        if y != x:
            self.st[L.ST_OVF] += 1
        return y

    def measure(self, rate_meas: int, rate_ref: int) -> tuple[int, int, int]:
        """Steps 1-2: the clamped inputs, the history, e, E and the correction scalar."""
        P, S = self.prm, self.st
        na1, mode = P[L.PRM_NA1], P[L.PRM_MODE]
        ymax, emax = P[L.PRM_RATE_MAX], P[L.PRM_E_MAX]
        y = clamp(rate_meas, -ymax, ymax)
        sp = clamp(rate_ref, -ymax, ymax)
        S[L.ST_YH : L.ST_YH + na1] = [y] + S[L.ST_YH : L.ST_YH + na1 - 1]
        e = clamp(self.narrow(y - S[L.ST_PRED]), -emax, emax)
        big_e = clamp(self.narrow(S[L.ST_E] + e), -emax, emax)
        S[L.ST_ERR], S[L.ST_E] = e, big_e
        s = {L.MODE_NONE: 0, L.MODE_ERROR: e, L.MODE_INTEGRAL: big_e}[mode]
        S[L.ST_CORR] = s
        return y, sp, s

    def rows(self, y: int, sp: int) -> tuple[int, list[int], list[int]]:
        """Step 3: ``(f_1 narrowed, every row's free response f_j (64-bit), w_j)``."""
        P, S = self.prm, self.st
        p, na1, nb = P[L.PRM_P], P[L.PRM_NA1], P[L.PRM_NB]
        yh, duh = S[L.ST_YH : L.ST_YH + na1], S[L.ST_DUH : L.ST_DUH + nb]
        w, free1, fs, ws = y, 0, [], []
        for j in range(p):
            fj = P[L.PRM_F + j * L.NA1_MAX : L.PRM_F + j * L.NA1_MAX + na1]
            hj = P[L.PRM_H + j * L.NB_MAX : L.PRM_H + j * L.NB_MAX + nb]
            f = round_shift(sum(a * b for a, b in zip(fj, yh)), P[L.PRM_SH_F]) + round_shift(
                sum(a * b for a, b in zip(hj, duh)), P[L.PRM_SH_H]
            )
            if j == 0:
                free1 = self.narrow(f)
            w = round_shift(P[L.PRM_ALPHA] * w + P[L.PRM_OMA] * sp, P[L.PRM_SH_ALPHA])
            fs.append(f)
            ws.append(w)
        return free1, fs, ws

    def apply(self, du: int, s: int, free1: int) -> int:
        """Steps 4-6: the clamp, the histories, the prediction, the code."""
        P, S = self.prm, self.st
        nb = P[L.PRM_NB]
        duh = S[L.ST_DUH : L.ST_DUH + nb]
        du_max, u_max, u_prev = P[L.PRM_DU_MAX], P[L.PRM_U_MAX], S[L.ST_U]
        u = clamp(u_prev + clamp(du, -du_max, du_max), -u_max, u_max)
        if abs(du) > du_max or abs(u_prev + clamp(du, -du_max, du_max)) > u_max:
            S[L.ST_SAT] += 1
        du = u - u_prev
        if nb:
            S[L.ST_DUH : L.ST_DUH + nb] = [du] + duh[:-1]
        S[L.ST_U] = u
        S[L.ST_PRED] = self.narrow(
            free1
            + round_shift(P[L.PRM_G1] * du, P[L.PRM_SH_G1])
            + round_shift(P[L.PRM_C1] * s, P[L.PRM_SH_C1])
        )
        return round_shift(u, P[L.PRM_SH_CODE])

    def step(self, rate_meas: int, rate_ref: int) -> int:
        P = self.prm
        y, sp, s = self.measure(rate_meas, rate_ref)
        free1, fs, ws = self.rows(y, sp)
        acc = sum(
            P[L.PRM_K + j] * self.narrow(round_shift(w - f, P[L.PRM_SH_ERR]))
            for j, (f, w) in enumerate(zip(fs, ws))
        )
        du = round_shift(acc, P[L.PRM_SH_K]) - round_shift(P[L.PRM_KC] * s, P[L.PRM_SH_KC])
        return self.apply(du, s, free1)
