"""The constrained step's problem and solver written plainly with numpy, for the tests:
the rows, right-hand sides and multiplier bounds built as matrices, FISTA on the dual,
and the exact solution by DAQP (an active-set solver, a test dependency only)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from host_tools.design.qp import QpDesign


@dataclass
class Problem:
    """One period's constrained problem, real units."""

    rc: np.ndarray  # corrected row errors, deg/s
    fc: np.ndarray  # corrected free response, deg/s
    sp: float  # set-point, deg/s
    step: float  # the step the envelope follows, deg/s
    u_prev: float  # code
    du_max: float
    u_max: float


def rhs(q: QpDesign, pb: Problem) -> tuple[np.ndarray, np.ndarray]:
    """``(b, ub)``: the unscaled right-hand sides and the scaled rows' multiplier bounds;
    a rate row that is off has the bound 0 (and a zero right-hand side)."""
    p = q.p
    hi_on = (q.envelope and pb.step > 0) or q.rate_limit_dps > 0
    lo_on = (q.envelope and pb.step < 0) or q.rate_limit_dps > 0
    edge = pb.sp + q.pct * pb.step
    hi = edge if q.envelope and pb.step > 0 else q.rate_limit_dps
    lo = edge if q.envelope and pb.step < 0 else -q.rate_limit_dps
    if q.rate_limit_dps > 0:
        hi, lo = min(hi, q.rate_limit_dps), max(lo, -q.rate_limit_dps)
    ones = np.ones(p)
    b = np.concatenate(
        [
            pb.du_max * ones,
            pb.du_max * ones,
            (pb.u_max - pb.u_prev) * ones,
            (pb.u_max + pb.u_prev) * ones,
            (hi - pb.fc) if hi_on else 0 * ones,
            (pb.fc - lo) if lo_on else 0 * ones,
        ]
    )
    ub = np.concatenate([np.full(4 * p, q.ub_hard), q.ub_soft * hi_on, q.ub_soft * lo_on])
    return b, ub


def fista(q: QpDesign, pb: Problem, y0: np.ndarray, n: int, step: float | None = None):
    """``n`` iterations of FISTA on the dual from ``y0``: ``(first move, y_n, d(y_n))``."""
    s = q.step if step is None else step
    b, ub = rhs(q, pb)
    As, bs = q.A * q.scale[:, None], b * q.scale
    zu = q.Kf @ pb.rc
    y, yp, w = y0.copy(), y0.copy(), y0.copy()
    t = 1.0
    for _ in range(n):
        z = zu - q.Hinv @ (As.T @ w)
        yp, y = y, np.clip(w + s * (As @ z - bs), 0.0, ub)
        t_next = (1.0 + np.sqrt(1.0 + 4.0 * t * t)) / 2.0
        w = y + (t - 1.0) / t_next * (y - yp)
        t = t_next
    g = -q.H @ zu
    tv = g + As.T @ y
    dual = -0.5 * tv @ q.Hinv @ tv - bs @ y
    return float((zu - q.Hinv @ (As.T @ y))[0]), y, float(dual)


def exact(q: QpDesign, pb: Problem):
    """The exact optimum of the penalised problem by DAQP: ``(moves, optimal value,
    multipliers of the scaled rows)``.

    DAQP is given the problem well conditioned (the problem is the same): the moves in
    the coordinates ``zeta = C' z`` (``H = C C'``), so that the curvature is the
    identity, each row of unit norm, and each active rate row's violation as a slack
    variable whose cost is the penalty of a unit of the normalised row."""
    import daqp

    p = q.p
    b, ub = rhs(q, pb)
    zu = q.Kf @ pb.rc
    g = -q.H @ zu
    chol = np.linalg.cholesky(q.H)
    back = np.linalg.inv(chol.T)  # z = back @ zeta
    soft = np.array([r for r in range(4 * p, 6 * p) if ub[r] > 0], dtype=int)
    keep = np.r_[np.arange(4 * p), soft].astype(int)
    rows = q.A[keep] @ back
    norm = np.linalg.norm(rows, axis=1)
    rows, bn = rows / norm[:, None], b[keep] / norm
    rho = ub[soft] * q.scale[soft]  # unscaled penalty per row
    n_s = soft.size
    hh = np.eye(p + n_s)
    hh[p:, p:] *= 1e-9  # DAQP wants H > 0: a curvature the slacks' cost hides
    f = np.r_[back.T @ g, rho * norm[4 * p :]]
    rows_s = np.zeros((keep.size, n_s))
    rows_s[4 * p + np.arange(n_s), np.arange(n_s)] = -1.0
    a = np.block([[rows, rows_s], [np.zeros((n_s, p)), -np.eye(n_s)]])
    bu = np.r_[bn, np.zeros(n_s)]
    x, _, flag, info = daqp.solve(
        hh, f, a, bu, np.full(bu.size, -1e30), np.zeros(bu.size, dtype=np.intc)
    )
    assert flag == 1, flag
    lam = np.zeros(q.A.shape[0])
    lam[keep] = np.asarray(info["lam"])[: keep.size] / norm
    z = back @ x[:p]
    value = 0.5 * z @ q.H @ z + g @ z + float(rho @ np.maximum(q.A[soft] @ z - b[soft], 0.0))
    return z, value, lam / q.scale
