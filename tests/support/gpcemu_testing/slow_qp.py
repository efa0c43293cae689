"""The constrained step's problem and solver written plainly with numpy, for the tests:
the rows, bounds and multiplier boxes built as matrices, FISTA on the dual, and the exact
solution by DAQP (an active-set solver, a test dependency only)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gpcemu.core.design.qp import QpDesign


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


def rhs(q: QpDesign, pb: Problem):
    """``(up, lo, ubh, ubl, hi_on, lo_on)``: each row's unscaled bounds ``lo <= a z <= up``
    and its scaled multiplier's box ``[-ubl, ubh]``; a rate row's side that is off takes
    the other side's bound (and a box side of 0)."""
    p = q.p
    hi_on = (q.envelope and pb.step > 0) or q.rate_limit_dps > 0
    lo_on = (q.envelope and pb.step < 0) or q.rate_limit_dps > 0
    edge = pb.sp + q.pct * pb.step
    hi = edge if q.envelope and pb.step > 0 else q.rate_limit_dps
    lo = edge if q.envelope and pb.step < 0 else -q.rate_limit_dps
    if q.rate_limit_dps > 0:
        hi, lo = min(hi, q.rate_limit_dps), max(lo, -q.rate_limit_dps)
    ones = np.ones(p)
    y_up = (hi - pb.fc) if hi_on else np.zeros(p)
    y_lo = (lo - pb.fc) if lo_on else np.zeros(p)
    up = np.r_[pb.du_max * ones, (pb.u_max - pb.u_prev) * ones, y_up if hi_on else y_lo]
    dn = np.r_[-pb.du_max * ones, (-pb.u_max - pb.u_prev) * ones, y_lo if lo_on else y_up]
    ubh = np.r_[np.full(2 * p, q.ub_hard), q.ub_soft * hi_on]
    ubl = np.r_[np.full(2 * p, q.ub_hard), q.ub_soft * lo_on]
    return up, dn, ubh, ubl, hi_on, lo_on


def fista(q: QpDesign, pb: Problem, y0: np.ndarray, n: int, step: float | None = None):
    """``n`` iterations of FISTA on the dual from ``y0``: ``(first move, y_n, d(y_n))``."""
    s = q.step if step is None else step
    up, dn, ubh, ubl, _, _ = rhs(q, pb)
    As, us, ls = q.A * q.scale[:, None], up * q.scale, dn * q.scale
    zu = q.Kf @ pb.rc
    y, yp, w = y0.copy(), y0.copy(), y0.copy()
    t = 1.0
    for _ in range(n):
        z = zu - q.Hinv @ (As.T @ w)
        v = w + s * (As @ z)
        yp, y = y, np.clip(v - np.clip(v, s * ls, s * us), -ubl, ubh)
        t_next = (1.0 + np.sqrt(1.0 + 4.0 * t * t)) / 2.0
        w = y + (t - 1.0) / t_next * (y - yp)
        t = t_next
    g = -q.H @ zu
    tv = g + As.T @ y
    dual = -0.5 * tv @ q.Hinv @ tv - (us @ np.maximum(y, 0.0) + ls @ np.minimum(y, 0.0))
    return float((zu - q.Hinv @ (As.T @ y))[0]), y, float(dual)


def exact(q: QpDesign, pb: Problem):
    """The exact optimum of the penalised problem by DAQP: ``(moves, optimal value,
    signed multipliers of the scaled rows)``.

    DAQP is given the problem well conditioned (the problem is the same): the moves in
    the coordinates ``zeta = C' z`` (``H = C C'``), so that the curvature is the
    identity, each row of unit norm, and each active side of a rate row's violation as a
    slack variable whose cost is the penalty of a unit of the normalised row."""
    import daqp

    p = q.p
    up, dn, _, _, hi_on, lo_on = rhs(q, pb)
    zu = q.Kf @ pb.rc
    g = -q.H @ zu
    back = np.linalg.inv(np.linalg.cholesky(q.H).T)  # z = back @ zeta
    rows = q.A @ back
    norm = np.linalg.norm(rows, axis=1)
    rows = rows / norm[:, None]
    soft = np.arange(2 * p, 3 * p)
    rho = q.ub_soft * q.scale[soft]  # unscaled penalty per row
    cons, bu, bl, costs = [rows[: 2 * p]], [up[: 2 * p] / norm[: 2 * p]], [], []
    bl.append(dn[: 2 * p] / norm[: 2 * p])
    for on, sign, bound in ((hi_on, 1.0, up), (lo_on, -1.0, dn)):
        if on:  # sign * (a z) - t <= sign * bound, t >= 0, cost rho t
            cons.append(sign * rows[soft])
            bu.append(sign * bound[soft] / norm[soft])
            bl.append(np.full(p, -1e30))
            costs.append(rho * norm[soft])
    n_s = p * len(costs)
    a = np.vstack(cons)
    a = np.hstack([a, np.zeros((a.shape[0], n_s))])
    for k in range(len(costs)):  # each active side's slacks
        a[2 * p + k * p + np.arange(p), p + k * p + np.arange(p)] = -1.0
    a = np.vstack([a, np.hstack([np.zeros((n_s, p)), -np.eye(n_s)])])
    bu_v = np.r_[np.concatenate(bu), np.zeros(n_s)]
    bl_v = np.r_[np.concatenate(bl), np.full(n_s, -1e30)]
    hh = np.eye(p + n_s)
    hh[p:, p:] *= 1e-9  # DAQP wants H > 0: a curvature the slacks' cost hides
    f = np.r_[back.T @ g, *(costs or [np.zeros(0)])]
    x, _, flag, info = daqp.solve(hh, f, a, bu_v, bl_v, np.zeros(bu_v.size, dtype=np.intc))
    assert flag == 1, flag
    lam = np.asarray(info["lam"])
    y = np.zeros(3 * p)
    y[: 2 * p] = lam[: 2 * p] / norm[: 2 * p]
    for k, (_, sign) in enumerate(s for s in ((hi_on, 1.0), (lo_on, -1.0)) if s[0]):
        y[soft] += sign * lam[2 * p + k * p : 2 * p + (k + 1) * p] / norm[soft]
    z = back @ x[:p]
    az = q.A @ z
    penalty = 0.0
    if hi_on:
        penalty += float(rho @ np.maximum(az[soft] - up[soft], 0.0))
    if lo_on:
        penalty += float(rho @ np.maximum(dn[soft] - az[soft], 0.0))
    value = 0.5 * z @ q.H @ z + g @ z + penalty
    return z, value, y / q.scale
