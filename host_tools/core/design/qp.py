"""The constrained step's offline design: its matrices, scaling, step size, momentum and
the multipliers' bound, and the a priori certificate of the solver after N iterations.

The problem is stated in :mod:`gpcemu_firmware.qp_layout`; the solver in
:mod:`gpcemu_firmware.qp_solve_float`. Everything here is float64 and exact to its rounding.

The certificate (exact arithmetic; the fixed-point terms are added by
``gpcemu.core.design.quantize_qp``):

* **Multipliers' bound.** Every optimal multiplier of a hard row is bounded over the
  operating range ``controller.qp_range_dps`` (:func:`multiplier_bound`, from the
  stationarity condition and the structure of the input rows); the solver clips the hard
  multipliers to that bound, which changes no solution in range, and the soft ones to
  ``rho / S_j`` (the exact penalty).
* **Dual gap.** FISTA on the dual with step ``1/L``, ``L = lambda_max(A_s H^-1 A_s')``:
  ``d* - d(y_N) <= 2 L D^2 / (N + 1)^2`` with ``D`` the diameter of the multipliers' box
  (Beck and Teboulle 2009, Thm. 4.4).
* **Moves.** ``d* - d(y) >= ||z(y) - z*||_H^2 / 2`` for every ``y`` of the box, so the
  first move is within ``sqrt(2 gap (H^-1)_00)`` codes of the optimum and each predicted
  rate within ``sqrt(2 gap (G H^-1 G')_jj)`` deg/s of the optimal plan's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from gpcemu.core.design.gpc import GpcDesign
from gpcemu.core.design.spec import FirmwareSpec, QpSpec
from gpcemu_firmware import qp_layout as Q
from gpcemu_firmware.layout import P_MAX


@dataclass(frozen=True)
class QpDesign:
    """The constrained problem of a design, float64, engineering units."""

    p: int
    n_iter: int
    H: np.ndarray  # G'QG + lambda I, (deg/s)^2 per code^2
    Hinv: np.ndarray
    Kf: np.ndarray  # H^-1 G'Q: unconstrained moves per row error, code per deg/s
    G: np.ndarray
    eps: np.ndarray  # correction weight of each row
    s_du: np.ndarray  # row scales
    s_u: np.ndarray
    s_y: np.ndarray
    A: np.ndarray  # the unscaled constraint rows, GROUPS * p x p
    scale: np.ndarray  # S of each row of A
    lipschitz: float  # L
    step: float  # 1 / L
    beta: np.ndarray  # momentum after iteration k
    ub_hard: float  # bound of a hard row's multiplier (scaled)
    ub_soft: np.ndarray  # bound of each rate row's multiplier: rho / S_j
    range_dps: float  # controller.qp_range_dps: |set-point path - free response| up to this
    row_error_dps: float  # |row error| up to this: the range plus the largest correction
    envelope: bool
    pct: float
    rate_limit_dps: float
    penalty: float

    @property
    def diameter(self) -> float:
        """``D``: the largest distance between two points of the multipliers' box."""
        return 2.0 * math.sqrt(2 * self.p * self.ub_hard**2 + float(np.sum(self.ub_soft**2)))


def multiplier_bound(H, Kf, G, range_dps, du_max, penalty) -> np.ndarray:
    """A bound on ``|y_du+_i - y_du-_i| + |y_u+_i - y_u-_i|`` (unscaled) for every
    optimal multiplier, for row errors within ``+-range_dps``.

    Stationarity gives ``alpha + T' kappa = nu``, ``nu = H (z_u - z*) - G' mu``, with
    ``alpha``, ``kappa`` the increment and code rows' signed multipliers and ``mu`` the
    rate rows' (``|mu| <= rho``). Where both ``alpha_i`` and ``kappa_i`` are nonzero they
    have the same sign (an increment at its upper bound and a code at its lower one would
    need ``u_{i-1} < -u_max``), so ``|alpha_i| + |kappa_i| <= |nu_i - nu_{i+1}| +
    |alpha_{i+1}|``, summed from the last move back.

    >>> multiplier_bound(np.eye(1), np.eye(1), np.eye(1), 1.0, 1.0, 0.0).tolist()
    [2.0]
    """
    zu_max = np.abs(Kf).sum(1) * range_dps
    nu = np.abs(H) @ (zu_max + du_max) + penalty * np.abs(G).sum(0)
    out = np.zeros(H.shape[0])
    nxt, acc = 0.0, 0.0
    for i in range(H.shape[0] - 1, -1, -1):
        acc += nu[i] + nxt
        nxt = nu[i]
        out[i] = acc
    return out


def rows(G: np.ndarray) -> np.ndarray:
    """The constraint rows in the solver's group order (:mod:`gpcemu_firmware.qp_layout`): the
    increments, the codes (``u(t-1)`` plus the moves' running sum), the predicted rates."""
    p = G.shape[0]
    return np.vstack([np.eye(p), np.tril(np.ones((p, p))), G])


def momentum(n: int) -> np.ndarray:
    """FISTA's ``beta_k = (t_k - 1) / t_{k+1}`` (``t_0 = 1``) after iteration k; 0 first.

    >>> momentum(4).round(4).tolist()
    [0.0, 0.2818, 0.434, 0.5311]
    """
    t = [1.0]
    for _ in range(n):
        t.append((1.0 + math.sqrt(1.0 + 4.0 * t[-1] ** 2)) / 2.0)
    return np.array([(t[k] - 1.0) / t[k + 1] for k in range(n)])


def eps_effective(d: GpcDesign) -> np.ndarray:
    """The weight of the correction scalar in each row's prediction: what makes the
    unconstrained first move ``k . (W - F) - kc s`` (``kc = k . eps``)."""
    if d.correction == "none":
        return np.zeros(d.p)
    if d.correction == "current":
        return np.ones(d.p)
    return np.asarray(d.eps, dtype=float)


def design_qp(d: GpcDesign, fw: FirmwareSpec, qp: QpSpec, n_iter: int) -> QpDesign:
    """The constrained problem of design ``d``, solved in ``n_iter`` iterations (the
    count :func:`gpcemu.core.qp_count.iterations` gives)."""
    du_max = fw.du_max_code
    p = d.p
    H = d.G.T @ np.diag(d.q) @ d.G + d.lam * np.eye(p)
    Hinv = np.linalg.inv(H)
    Hinv = (Hinv + Hinv.T) / 2.0
    Kf = Hinv @ d.G.T @ np.diag(d.q)
    A = rows(d.G)
    scale = 1.0 / np.sqrt(np.einsum("ij,jk,ik->i", A, Hinv, A))
    As = A * scale[:, None]
    lip = float(np.linalg.eigvalsh(As @ Hinv @ As.T).max())
    s_du, s_u, s_y = scale[:p], scale[p : 2 * p], scale[2 * p :]
    ub_soft = qp.penalty / s_y
    R = qp.range_dps
    eps = eps_effective(d)
    # the row errors w_j - f_j - eps_j s: the operating range, and the correction, whose
    # scalar s the step clamps to +-controller.error_limit_dps
    s_max = fw.correction_bound_dps(d.correction)
    row_error = R + float(np.abs(eps).max()) * s_max
    pct = qp.envelope_pct / 100.0
    ub_hard = float(multiplier_bound(H, Kf, d.G, R, du_max, qp.penalty).max())
    ub_hard /= float(min(s_du.min(), s_u.min()))
    return QpDesign(
        p=p,
        n_iter=n_iter,
        H=H,
        Hinv=Hinv,
        Kf=Kf,
        G=d.G.copy(),
        eps=eps,
        s_du=s_du,
        s_u=s_u,
        s_y=s_y,
        A=A,
        scale=scale,
        lipschitz=lip,
        step=1.0 / lip,
        beta=momentum(n_iter),
        ub_hard=ub_hard,
        ub_soft=ub_soft,
        range_dps=R,
        row_error_dps=row_error,
        envelope=qp.envelope,
        pct=pct,
        rate_limit_dps=qp.rate_limit_dps,
        penalty=qp.penalty,
    )


def pack_qp(q: QpDesign) -> np.ndarray:
    """The float64 reference's constrained-problem parameter array."""
    prm = np.zeros(Q.QP_PRM_SIZE)
    p = q.p
    prm[Q.QP_N] = q.n_iter
    prm[Q.QP_ENV] = 1.0 if q.envelope else 0.0
    prm[Q.QP_PCT] = q.pct
    prm[Q.QP_RLIM] = q.rate_limit_dps
    prm[Q.QP_STEP] = q.step
    prm[Q.QP_UB_HARD] = q.ub_hard
    prm[Q.QP_SA : Q.QP_SA + p] = q.s_du
    prm[Q.QP_SC : Q.QP_SC + p] = q.s_u
    prm[Q.QP_SM : Q.QP_SM + p] = q.s_y
    prm[Q.QP_EPS : Q.QP_EPS + p] = q.eps
    prm[Q.QP_UB_SOFT : Q.QP_UB_SOFT + p] = q.ub_soft
    prm[Q.QP_BETA : Q.QP_BETA + q.n_iter] = q.beta
    gs = q.G * q.s_y[:, None]
    for i in range(p):
        prm[Q.QP_KF + i * P_MAX : Q.QP_KF + i * P_MAX + p] = q.Kf[i]
        prm[Q.QP_HINV + i * P_MAX : Q.QP_HINV + i * P_MAX + p] = q.Hinv[i]
        prm[Q.QP_GS + i * P_MAX : Q.QP_GS + i * P_MAX + p] = gs[i]
    return prm


def certificate(q: QpDesign, grad_err: float = 0.0, step: float | None = None) -> dict:
    """The a priori bounds after ``N`` iterations: the dual gap, the first move's distance
    from the optimum (code) and the predicted rates' (deg/s). ``grad_err`` bounds the
    error of each computed gradient (the fixed point's rounding; Schmidt, Le Roux and
    Bach, NIPS 2011, Prop. 2) and ``step`` is the step actually used (at most ``1/L``)."""
    n = q.n_iter
    s = q.step if step is None else step
    lip = 1.0 / s  # the bound holds for any L' >= L with step 1/L'
    valid = s * q.lipschitz <= 1.0
    reach = q.diameter + grad_err * n * (n + 1) / lip
    gap = 2.0 * lip * reach**2 / (n + 1) ** 2
    ghg = np.einsum("ij,jk,ik->i", q.G, q.Hinv, q.G)
    return {
        "valid": bool(valid),
        "iterations": n,
        "lipschitz": q.lipschitz,
        "step": s,
        "diameter": q.diameter,
        "multiplier_bound": q.ub_hard,
        "range_dps": q.range_dps,
        "dual_gap": gap,
        "first_move_code": math.sqrt(2.0 * gap * q.Hinv[0, 0]),
        "rate_dps": math.sqrt(2.0 * gap * float(ghg.max())),
    }


def feasible_plan(z: np.ndarray, u_prev: float, du_max: float, u_max: float) -> np.ndarray:
    """``z`` made feasible for the hard rows: each move clamped to its increment bound,
    then the code it reaches to its code bound (the clamp applied move by move).

    >>> feasible_plan(np.array([5.0, -1.0, 9.0]), 0.0, 4.0, 6.0).tolist()
    [4.0, -1.0, 3.0]
    """
    out = np.empty_like(z)
    u = u_prev
    for i, zi in enumerate(z):
        un = min(max(u + min(max(zi, -du_max), du_max), -u_max), u_max)
        out[i] = un - u
        u = un
    return out


def posterior(
    q: QpDesign, words: dict, u_prev: float, du_max: float, u_max: float, step: float | None = None
) -> dict[str, float]:
    """The a posteriori certificate of one solve: the duality gap of the plan
    :func:`feasible_plan` makes of the multipliers, which bounds its suboptimality, and
    from it the distance of its first move (code) and of its predicted rates (deg/s) from
    the optimal plan's. ``words``: the solver's unconstrained moves ``zu``, step-scaled
    upper and lower bounds ``th``, ``tl`` (the rate rows' are used), multiplier bounds
    ``ubh``, ``ubl`` and multipliers ``y`` (groups x p), as
    ``gpcemu.core.design.quantize_qp.QuantizedQp.to_float`` gives them; ``step``: the step
    they were scaled by (the fixed point's, rounded down), 1/L if not given."""
    zu, th, tl, ubh, ubl, y = (words[k] for k in ("zu", "th", "tl", "ubh", "ubl", "y"))
    p = q.p
    As = q.A * q.scale[:, None]
    yv = np.asarray(y, dtype=float).reshape(-1)
    s = q.step if step is None else step
    up = np.asarray(th, dtype=float).reshape(-1) / s
    lo = np.asarray(tl, dtype=float).reshape(-1) / s
    # the hard rows' bounds from the bounds themselves, so that the plan is feasible for
    # them exactly (the rate rows' come from the solver)
    up[:p], lo[:p] = q.s_du * du_max, -q.s_du * du_max
    up[p : 2 * p], lo[p : 2 * p] = q.s_u * (u_max - u_prev), q.s_u * (-u_max - u_prev)
    hb = np.asarray(ubh, dtype=float).reshape(-1)
    lb = np.asarray(ubl, dtype=float).reshape(-1)
    g = -q.H @ np.asarray(zu, dtype=float)
    t = g + As.T @ yv
    support = float(up @ np.maximum(yv, 0.0) + lo @ np.minimum(yv, 0.0))
    dual = -0.5 * t @ q.Hinv @ t - support
    z = feasible_plan(-q.Hinv @ t, u_prev, du_max, u_max)
    az = As @ z
    soft = slice(2 * p, 3 * p)
    penalty = hb[soft] @ np.maximum(az[soft] - up[soft], 0.0)
    penalty += lb[soft] @ np.maximum(lo[soft] - az[soft], 0.0)
    primal = 0.5 * z @ q.H @ z + g @ z + float(penalty)
    gap = max(float(primal - dual), 0.0)
    ghg = np.einsum("ij,jk,ik->i", q.G, q.Hinv, q.G)
    return {
        "gap": gap,
        "first_move_code": math.sqrt(2.0 * gap * q.Hinv[0, 0]),
        "rate_dps": math.sqrt(2.0 * gap * float(ghg.max())),
        "first_move": float(z[0]),
    }


def posterior_many(
    q: QpDesign,
    words: dict[str, np.ndarray],
    u_prev: np.ndarray,
    du_max: float,
    u_max: float,
    step: float | None = None,
) -> dict[str, np.ndarray]:
    """:func:`posterior` of many solves at once: each of ``words`` stacked over the solves
    (a leading axis), ``u_prev`` one code per solve; the same figures, one per solve."""
    p, n = q.p, len(u_prev)
    As = q.A * q.scale[:, None]
    s = q.step if step is None else step
    yv = np.asarray(words["y"], dtype=float).reshape(n, -1)
    up = np.asarray(words["th"], dtype=float).reshape(n, -1) / s
    lo = np.asarray(words["tl"], dtype=float).reshape(n, -1) / s
    up[:, :p], lo[:, :p] = q.s_du * du_max, -q.s_du * du_max
    up[:, p : 2 * p] = q.s_u * (u_max - u_prev[:, None])
    lo[:, p : 2 * p] = q.s_u * (-u_max - u_prev[:, None])
    hb = np.asarray(words["ubh"], dtype=float).reshape(n, -1)
    lb = np.asarray(words["ubl"], dtype=float).reshape(n, -1)
    g = -np.asarray(words["zu"], dtype=float) @ q.H.T
    t = g + yv @ As
    support = (up * np.maximum(yv, 0.0)).sum(1) + (lo * np.minimum(yv, 0.0)).sum(1)
    dual = -0.5 * np.einsum("ni,ij,nj->n", t, q.Hinv, t) - support
    zr = -t @ q.Hinv.T
    z = np.empty_like(zr)
    u = np.asarray(u_prev, dtype=float).copy()
    for i in range(p):  # feasible_plan, move by move, every solve at once
        un = np.minimum(
            np.maximum(u + np.minimum(np.maximum(zr[:, i], -du_max), du_max), -u_max), u_max
        )
        z[:, i] = un - u
        u = un
    az = z @ As.T
    soft = slice(2 * p, 3 * p)
    penalty = (hb[:, soft] * np.maximum(az[:, soft] - up[:, soft], 0.0)).sum(1)
    penalty += (lb[:, soft] * np.maximum(lo[:, soft] - az[:, soft], 0.0)).sum(1)
    primal = 0.5 * np.einsum("ni,ij,nj->n", z, q.H, z) + (g * z).sum(1) + penalty
    gap = np.maximum(primal - dual, 0.0)
    ghg = float(np.einsum("ij,jk,ik->i", q.G, q.Hinv, q.G).max())
    return {
        "gap": gap,
        "first_move_code": np.sqrt(2.0 * gap * q.Hinv[0, 0]),
        "rate_dps": np.sqrt(2.0 * gap * ghg),
        "first_move": z[:, 0],
    }
