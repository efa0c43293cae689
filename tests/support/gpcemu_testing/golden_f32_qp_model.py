"""The single-precision constrained step in plain numpy float32 scalars: slow, obvious,
independent of Numba.

Written from the specification in firmware/qp_layout.py and firmware/qp_solve_float.py's
docstrings (the scaled interval rows, the proximal step, the momentum, the warm start)
with the float32 arithmetic of tests/golden_f32_model.py: every operation one IEEE
single operation, its result flushed when subnormal, the sums left to right as the
specification writes them. Lists instead of the layout's scratch: only the state that
carries over (the set-point, its step, the multipliers) is kept.
"""

from __future__ import annotations

from gpcemu_firmware import layout as L
from gpcemu_firmware import qp_layout as Q
from gpcemu_firmware.layout import P_MAX
from gpcemu_testing.golden_f32_model import F32, GoldenF32Gpc, add, clamp, mul, sub

ZERO = F32(0.0)


class GoldenF32QpGpc(GoldenF32Gpc):
    def __init__(self, prm, qp):
        super().__init__(prm)
        self.qp = [F32(v) for v in qp]
        self.sp, self.step_dps = ZERO, ZERO
        p = self.shape()[0]
        self.y = [[ZERO] * p for _ in range(Q.GROUPS)]  # multipliers of the scaled rows

    def at(self, k: int) -> F32:
        return self.qp[k]

    def step(self, rate_meas, rate_ref) -> F32:
        P, C = self.prm, self.qp
        p = self.shape()[0]
        y, sp, s = self.measure(rate_meas, rate_ref)
        if sp != self.sp:
            self.step_dps, self.sp = sub(sp, y), sp
        w, free1, rc, fc = y, ZERO, [], []
        for j in range(p):
            f = self.free(j)
            if j == 0:
                free1 = f
            w = add(mul(P[L.PRM_ALPHA], w), mul(P[L.PRM_OMA], sp))
            corr = mul(C[Q.QP_EPS + j], s)
            rc.append(sub(sub(w, f), corr))
            fc.append(add(f, corr))
        du = self.solve(rc, fc, sp)
        return self.finish(du, s, free1)

    def bounds(self, fc, sp):
        """Per group and row: (step * lower bound, step * upper bound, lower box, upper box)."""
        P, C, p = self.prm, self.qp, self.shape()[0]
        env, rlim, step = C[Q.QP_ENV] != ZERO, C[Q.QP_RLIM], self.step_dps
        edge = add(sp, mul(C[Q.QP_PCT], step))
        hi_on = (env and step > ZERO) or rlim > ZERO
        lo_on = (env and step < ZERO) or rlim > ZERO
        hi = edge if env and step > ZERO else rlim
        lo = edge if env and step < ZERO else -rlim
        if rlim > ZERO:
            hi, lo = min(hi, rlim), max(lo, -rlim)
        s, hard = C[Q.QP_STEP], C[Q.QP_UB_HARD]
        du_max, u_max, u_prev = P[L.PRM_DU_MAX], P[L.PRM_U_MAX], self.st[L.ST_U]
        rows = [[], [], []]
        for i in range(p):
            sa, sc, sm = C[Q.QP_SA + i], C[Q.QP_SC + i], C[Q.QP_SM + i]
            rows[Q.G_DU].append((mul(s, mul(sa, -du_max)), mul(s, mul(sa, du_max)), hard, hard))
            rows[Q.G_U].append(
                (
                    mul(s, mul(sc, sub(-u_max, u_prev))),
                    mul(s, mul(sc, sub(u_max, u_prev))),
                    hard,
                    hard,
                )
            )
            th = mul(s, mul(sm, sub(hi, fc[i]))) if hi_on else ZERO
            tl = mul(s, mul(sm, sub(lo, fc[i]))) if lo_on else ZERO
            soft = C[Q.QP_UB_SOFT + i]
            rows[Q.G_Y].append(
                (
                    tl if lo_on else th,
                    th if hi_on else tl,
                    soft if lo_on else ZERO,
                    soft if hi_on else ZERO,
                )
            )
        return rows

    def moves(self, y, zu, rows):
        """``z = z_u - H^-1 A' y`` (the first ``rows`` moves)."""
        C, p = self.qp, self.shape()[0]
        v, tail = [ZERO] * p, ZERO
        for i in range(p - 1, -1, -1):
            tail = add(tail, mul(C[Q.QP_SC + i], y[Q.G_U][i]))
            acc = add(tail, mul(C[Q.QP_SA + i], y[Q.G_DU][i]))
            for j in range(i, p):
                acc = add(acc, mul(C[Q.QP_GS + j * P_MAX + i], y[Q.G_Y][j]))
            v[i] = acc
        out = []
        for i in range(rows):
            z = zu[i]
            for j in range(p):
                z = sub(z, mul(C[Q.QP_HINV + i * P_MAX + j], v[j]))
            out.append(z)
        return out

    def solve(self, rc, fc, sp) -> F32:
        C, p = self.qp, self.shape()[0]
        zu = []
        for i in range(p):
            acc = ZERO
            for j in range(p):
                acc = add(acc, mul(C[Q.QP_KF + i * P_MAX + j], rc[j]))
            zu.append(acc)
        rows = self.bounds(fc, sp)
        y = [[g[i + 1] if i < p - 1 else ZERO for i in range(p)] for g in self.y]
        w = [list(g) for g in y]
        step = C[Q.QP_STEP]

        def prox(g, i, a):
            tl, th, lo, hi = rows[g][i]
            v = add(w[g][i], mul(step, a))
            return clamp(sub(v, clamp(v, tl, th)), -lo, hi)

        for k in range(int(C[Q.QP_N])):
            z = self.moves(w, zu, p)
            new, cum = [[ZERO] * p for _ in range(Q.GROUPS)], ZERO
            for i in range(p):
                cum = add(cum, z[i])
                gz = ZERO
                for j in range(i + 1):
                    gz = add(gz, mul(C[Q.QP_GS + i * P_MAX + j], z[j]))
                new[Q.G_DU][i] = prox(Q.G_DU, i, mul(C[Q.QP_SA + i], z[i]))
                new[Q.G_U][i] = prox(Q.G_U, i, mul(C[Q.QP_SC + i], cum))
                new[Q.G_Y][i] = prox(Q.G_Y, i, gz)
            beta = C[Q.QP_BETA + k]
            w = [[add(n, mul(beta, sub(n, o))) for n, o in zip(gn, go)] for gn, go in zip(new, y)]
            y = new
        self.y = y
        return self.moves(y, zu, 1)[0]
