"""A slow, obvious GPC written from the paper's equations, to check the kernels.

It builds the predictions by running the CARIMA model forward (no F, H), forms
W in closed form ``w_j = alpha^j y + (1 - alpha^j) SP``, solves the whole of
eq. (21) for dU and applies its first element with the clamps of docs/paper-notes.md, reading 5.
"""

from __future__ import annotations

import numpy as np


def simulate_model(a, b, y_hist, du_hist, du_future, p):
    """Run the CARIMA recursion y(t+j) = -sum atil_i y(t+j-i) + sum b_i du(t+j-1-i)."""
    atil = np.convolve(a, [1.0, -1.0])
    y = {-i: y_hist[i] for i in range(len(y_hist))}
    du = {-(i + 1): du_hist[i] for i in range(len(du_hist))}
    du.update({m: du_future[m] for m in range(len(du_future))})
    for j in range(1, p + 1):
        y[j] = -sum(atil[i] * y.get(j - i, 0.0) for i in range(1, len(atil))) + sum(
            b[i] * du.get(j - 1 - i, 0.0) for i in range(len(b))
        )
    return np.array([y[j] for j in range(1, p + 1)])


class SlowGpc:
    def __init__(
        self,
        a,
        b,
        p,
        lam,
        alpha,
        q,
        eps,
        correction,
        u_max,
        du_max,
        e_max,
        y_max,
        error_reference="corrected",
    ):
        self.y_max = y_max
        self.a, self.b, self.p = np.asarray(a), np.asarray(b), p
        self.lam, self.alpha, self.q, self.eps = lam, alpha, np.asarray(q), np.asarray(eps)
        self.correction, self.u_max, self.du_max, self.e_max = correction, u_max, du_max, e_max
        self.corrected = error_reference == "corrected"
        self.yh = np.zeros(len(a))
        self.duh = np.zeros(len(b) - 1)
        self.u = self.big_e = self.pred = 0.0
        na, nb = len(a) - 1, len(b) - 1
        self.G = np.column_stack(
            [
                simulate_model(self.a, self.b, np.zeros(na + 1), np.zeros(nb), np.eye(p)[i], p)
                for i in range(p)
            ]
        )

    def step(self, y: float, sp: float) -> float:
        y = float(np.clip(y, -self.y_max, self.y_max))
        sp = float(np.clip(sp, -self.y_max, self.y_max))
        self.yh = np.r_[y, self.yh[:-1]]
        e = float(np.clip(y - self.pred, -self.e_max, self.e_max))
        self.big_e = float(np.clip(self.big_e + e, -self.e_max, self.e_max))
        corr = {
            "none": np.zeros(self.p),
            "current": np.full(self.p, e),
            "weighted": self.eps * e,
            "integral": self.eps * self.big_e,
        }[self.correction]
        free = simulate_model(self.a, self.b, self.yh, self.duh, np.zeros(self.p), self.p)
        j = np.arange(1, self.p + 1)
        w = self.alpha**j * y + (1 - self.alpha**j) * sp
        Q = np.diag(self.q)
        dU = np.linalg.solve(
            self.G.T @ Q @ self.G + self.lam * np.eye(self.p), self.G.T @ Q @ (w - free - corr)
        )
        du = float(np.clip(dU[0], -self.du_max, self.du_max))
        u = float(np.clip(self.u + du, -self.u_max, self.u_max))
        du = u - self.u
        self.u = u
        if self.duh.size:
            self.duh = np.r_[du, self.duh[:-1]]
        self.pred = free[0] + self.G[0, 0] * du + (corr[0] if self.corrected else 0.0)
        return u
