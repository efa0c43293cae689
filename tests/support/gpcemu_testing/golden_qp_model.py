"""The constrained step in plain Python ints: slow, obvious, independent.

Written from the specification in firmware/qp_layout.py and firmware/qp_solve_float.py's
docstrings (the problem, the scaled interval rows, the proximal step, the momentum, the
warm start) and the formats of firmware/qp_solve.py, with the clamp step's parts from
tests/golden_model.py. Lists instead of the layout's scratch: only the state that
carries over (the set-point, its step, the multipliers) is kept.
"""

from __future__ import annotations

from gpcemu_firmware import layout as L
from gpcemu_firmware import qp_layout as Q
from gpcemu_firmware.layout import P_MAX
from gpcemu_testing.golden_model import GoldenGpc, clamp, round_shift


class GoldenQpGpc(GoldenGpc):
    def __init__(self, prm, qp):
        super().__init__(prm)
        self.qp = [int(v) for v in qp]
        p = self.prm[L.PRM_P]
        self.sp = 0
        self.step_dps = 0  # the step the envelope follows, QY
        self.y = [[0] * p for _ in range(Q.GROUPS)]  # multipliers, QD

    def words(self, p: int, at: int) -> list[int]:
        return self.qp[at : at + p]

    def matrix(self, p: int, at: int) -> list[list[int]]:
        return [self.qp[at + i * P_MAX : at + i * P_MAX + p] for i in range(p)]

    def step(self, rate_meas: int, rate_ref: int) -> int:
        P, C = self.prm, self.qp
        p = P[L.PRM_P]
        y, sp, s = self.measure(rate_meas, rate_ref)
        step = self.narrow(sp - y)
        if sp != self.sp:
            self.step_dps, self.sp = step, sp
        elif step != sp - y:  # computed every call, counted only when it is kept
            self.st[L.ST_OVF] -= 1
        free1, fs, ws = self.rows(y, sp)
        eps = self.words(p, Q.QP_EPS)
        corr = [round_shift(eps[j] * s, C[Q.QP_SH_EPS]) for j in range(p)]
        rc = [self.narrow(round_shift(ws[j] - fs[j], P[L.PRM_SH_ERR]) - corr[j]) for j in range(p)]
        fc = [self.narrow(round_shift(fs[j], P[L.PRM_SH_ERR]) + corr[j]) for j in range(p)]
        du = self.solve(rc, fc, sp) * (1 << C[Q.QP_SH_ZU])
        return self.apply(du, s, free1)

    def bounds(self, fc: list[int], sp: int):
        """Each row's step-scaled bounds ``(tl, th)`` and box ``(-ubl, ubh)``."""
        P, C = self.prm, self.qp
        p = P[L.PRM_P]
        env, rlim, st = C[Q.QP_ENV] != 0, C[Q.QP_RLIM], self.step_dps
        edge = round_shift(sp, C[Q.QP_SH_YE]) + round_shift(C[Q.QP_PCT] * st, C[Q.QP_SH_PCT])
        hi_on, lo_on = (env and st > 0) or rlim > 0, (env and st < 0) or rlim > 0
        hi = edge if env and st > 0 else rlim
        lo = edge if env and st < 0 else -rlim
        if rlim > 0:
            hi, lo = min(hi, rlim), max(lo, -rlim)
        hi, lo = self.narrow(hi), self.narrow(lo)
        u_prev = self.st[L.ST_U]
        sh = C[Q.QP_SH_UZ]
        du_z = round_shift(P[L.PRM_DU_MAX], sh)
        up_z = round_shift(P[L.PRM_U_MAX] - u_prev, sh)
        dn_z = round_shift(-P[L.PRM_U_MAX] - u_prev, sh)

        def thr(scale: int, x: int, shift: int) -> int:
            b = self.narrow(round_shift(scale * x, shift))
            return self.narrow(round_shift(C[Q.QP_STEP] * b, C[Q.QP_SH_STEP]))

        sa, sc, sm = (self.words(p, at) for at in (Q.QP_SA, Q.QP_SC, Q.QP_SM))
        ub, soft = C[Q.QP_UB_HARD], self.words(p, Q.QP_UB_SOFT)
        rows = []
        for i in range(p):
            th = thr(sm[i], hi - fc[i] if hi_on else 0, C[Q.QP_SH_SM])
            tl = thr(sm[i], lo - fc[i] if lo_on else 0, C[Q.QP_SH_SM])
            rows.append(
                (
                    (thr(sa[i], -du_z, C[Q.QP_SH_SZ]), thr(sa[i], du_z, C[Q.QP_SH_SZ]), ub, ub),
                    (thr(sc[i], dn_z, C[Q.QP_SH_SZ]), thr(sc[i], up_z, C[Q.QP_SH_SZ]), ub, ub),
                    (
                        tl if lo_on else th,
                        th if hi_on else tl,
                        soft[i] if lo_on else 0,
                        soft[i] if hi_on else 0,
                    ),
                )
            )
        return [[rows[i][g] for i in range(p)] for g in range(Q.GROUPS)]

    def moves(self, at: list[list[int]], zu: list[int], rows: int) -> list[int]:
        """``z = z_u - H^-1 A' y``, the first ``rows`` moves (QZ)."""
        C, p = self.qp, self.prm[L.PRM_P]
        sa, sc = self.words(p, Q.QP_SA), self.words(p, Q.QP_SC)
        gs, hinv = self.matrix(p, Q.QP_GS), self.matrix(p, Q.QP_HINV)
        v = [0] * p
        for i in range(p):
            acc_s = sum(sc[k] * at[Q.G_U][k] for k in range(i, p)) + sa[i] * at[Q.G_DU][i]
            acc_g = sum(gs[j][i] * at[Q.G_Y][j] for j in range(i, p))
            v[i] = self.narrow(
                round_shift(acc_s, C[Q.QP_SH_SY]) + round_shift(acc_g, C[Q.QP_SH_GSY])
            )
        return [
            self.narrow(
                zu[i] - round_shift(sum(hinv[i][j] * v[j] for j in range(p)), C[Q.QP_SH_HI])
            )
            for i in range(rows)
        ]

    def solve(self, rc: list[int], fc: list[int], sp: int) -> int:
        """The first move after N iterations, QZ."""
        C, p = self.qp, self.prm[L.PRM_P]
        kf = self.matrix(p, Q.QP_KF)
        zu = [
            self.narrow(round_shift(sum(kf[i][j] * rc[j] for j in range(p)), C[Q.QP_SH_KF]))
            for i in range(p)
        ]
        box = self.bounds(fc, sp)
        self.y = [row[1:] + [0] for row in self.y]  # warm start: one move on
        prev = [row[:] for row in self.y]
        w = [row[:] for row in self.y]
        sa, sc, gs = self.words(p, Q.QP_SA), self.words(p, Q.QP_SC), self.matrix(p, Q.QP_GS)
        for k in range(C[Q.QP_N]):
            z = self.moves(w, zu, p)
            cum = 0
            for i in range(p):
                cum = self.narrow(cum + z[i])
                a = (
                    round_shift(sa[i] * z[i], C[Q.QP_SH_SZ]),
                    round_shift(sc[i] * cum, C[Q.QP_SH_SZ]),
                    round_shift(sum(gs[i][j] * z[j] for j in range(i + 1)), C[Q.QP_SH_GSZ]),
                )
                for g in range(Q.GROUPS):
                    tl, th, ubl, ubh = box[g][i]
                    v = self.narrow(
                        w[g][i] + round_shift(C[Q.QP_STEP] * self.narrow(a[g]), C[Q.QP_SH_STEP])
                    )
                    prev[g][i], self.y[g][i] = self.y[g][i], clamp(v - clamp(v, tl, th), -ubl, ubh)
            beta = C[Q.QP_BETA + k]
            w = [
                [
                    self.narrow(
                        self.y[g][i]
                        + round_shift(beta * (self.y[g][i] - prev[g][i]), C[Q.QP_SH_BETA])
                    )
                    for i in range(p)
                ]
                for g in range(Q.GROUPS)
            ]
        return self.moves(self.y, zu, 1)[0]
