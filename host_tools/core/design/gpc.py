"""Controller design: discretisation of the plant and the GPC matrices.

Readings of the paper (``docs/paper-notes.md``, readings 1 and 2) are taken here:

* CARIMA with a one-sample delay, ``A(q^-1) y(t) = B(q^-1) u(t-1) + xi(t)/Delta``,
  with ``B = b0 + b1 q^-1 + ...`` taken from the numerator of the discrete model.
* Prediction rows ``j = 1..p`` pair ``y^(t+j)`` with ``w_j``; ``G`` is the ``p x p``
  lower-triangular Toeplitz matrix of the model's step response ``g_1..g_p``
  (``g_1 = b0``).
* The free response ``Y^t = F yhist + H duhist`` is linear in the measured outputs
  ``y(t), ..., y(t-na)`` and the past increments ``du(t-1), ..., du(t-nb)``.

Units: rates in deg/s, the control in DSP code units (1 code = 0.00375 V).

Examples
--------
>>> num, den = discretize(0.05358, 0.001667, 0.7588, 1e-3, "bilinear")
>>> [round(c * 1e6, 3) for c in num]
[6.545, 13.09, 6.545]
>>> [float(f"{c:.4g}") for c in den]
[1.0, -1.629, 0.6292]
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import linalg

from gpcemu.core.design.names import (
    CORRECTIONS,
    DISCRETIZATIONS,
    ORDER_MAX,
    P_MAX,
    weight_list,
)


def discretize(
    gain_dps_per_code: float, a2_s2: float, a1_s: float, ts_s: float, method: str = "bilinear"
) -> tuple[list[float], list[float]]:
    """Discretise ``G(s) = K / (a2 s^2 + a1 s + 1)`` at period ``ts_s``.

    Returns ``(num, den)`` in powers of ``z^-1`` with ``den[0] = 1``. ``method``
    is ``"bilinear"`` (Tustin, the paper's eq. (24)) or ``"zoh"``.
    """
    if method not in DISCRETIZATIONS:
        raise ValueError(
            f"discretisation method {method!r} (allowed: {', '.join(DISCRETIZATIONS)})"
        )
    num_d, den_d = _cont2discrete(gain_dps_per_code, a2_s2, a1_s, ts_s, method)
    num = np.atleast_1d(np.squeeze(num_d)) / den_d[0]
    den = np.asarray(den_d, dtype=float) / den_d[0]
    if method == "zoh":
        # ZOH has no direct feed-through: drop the leading zero so that the model
        # keeps the CARIMA form B(q^-1) u(t-1) with b0 first.
        num = num[1:] if abs(num[0]) < 1e-300 else num
    return [float(c) for c in num], [float(c) for c in den]


def _cont2discrete(k: float, a2: float, a1: float, dt: float, method: str):
    """``scipy.signal.cont2discrete`` of ``k / (a2 s^2 + a1 s + 1)``, ``(num, den)``: the
    same operations in the same order (its tf2ss, the generalised bilinear transform with
    alpha 1/2 or the zero-order hold, its ss2tf), so the same bits, without importing
    ``scipy.signal`` (half a second at start-up). Tested against scipy in the suite."""
    num = np.array([k]) / a2  # tf2ss: normalise, controllable canonical form
    den = np.array([a2, a1, 1.0]) / a2
    num = np.hstack((np.zeros((1, 2)), np.atleast_2d(num)))
    a = np.r_[-np.array([den[1:]]), np.eye(1, 2)]
    b = np.eye(2, 1)
    c = num[:, 1:] - np.outer(num[:, 0], den[1:])
    d = np.atleast_2d(num[:, 0]).reshape((1, 1))
    if method == "bilinear":  # gbt, alpha = 0.5
        ima = np.eye(2) - 0.5 * dt * a
        ad = linalg.solve(ima, np.eye(2) + (1.0 - 0.5) * dt * a)
        bd = linalg.solve(ima, dt * b)
        cd = linalg.solve(ima.transpose(), c.transpose()).transpose()
        dd = d + 0.5 * np.dot(c, bd)
    else:  # zoh
        em = np.vstack((np.hstack((a, b)), np.hstack((np.zeros((1, 2)), np.zeros((1, 1))))))
        ms = linalg.expm(dt * em)[:2, :]
        ad, bd, cd, dd = ms[:, 0:2], ms[:, 2:], c, d
    den_d = np.poly(ad)  # ss2tf
    num_d = np.empty((1, 3))
    num_d[0] = np.poly(ad - np.dot(bd, np.atleast_2d(cd[0, :]))) + (dd[0] - 1) * den_d
    return num_d, den_d


def scale_denominator(den: list[float], factor: float) -> list[float]:
    """Multiply the denominator coefficients ``a_1..a_na`` by ``factor`` (eq. (25)).

    >>> [round(c, 4) for c in scale_denominator([1.0, -1.629, 0.6292], 1.15)]
    [1.0, -1.8733, 0.7236]
    """
    return [1.0] + [float(c) * factor for c in den[1:]]


def weights(p: int, slope: float, index_origin: int, base: float = 1.0) -> np.ndarray:
    """Weights ``base + slope * (j - index_origin)`` for rows ``j = 1..p``.

    >>> weights(3, 0.1, 0).round(3).tolist()
    [1.1, 1.2, 1.3]
    >>> weights(3, 3.4, 1).round(3).tolist()
    [1.0, 4.4, 7.8]
    """
    return np.array(weight_list(p, slope, index_origin, base))


@dataclass(frozen=True)
class GpcDesign:
    """Everything the controller needs, in float64 and in engineering units.

    Attributes
    ----------
    a, b : model polynomials, ``a[0] = 1`` (rates in deg/s, input in code).
    atil : ``Delta * A``, the CARIMA output recursion, length ``na + 2``.
    g : step response ``g_1..g_p`` (deg/s per code).
    G : ``p x p`` lower-triangular Toeplitz matrix of ``g``.
    F : ``p x (na+1)`` free-response weights on ``y(t), ..., y(t-na)``.
    H : ``p x nb`` free-response weights on ``du(t-1), ..., du(t-nb)``.
    q, eps : error and correction weights per row.
    k : first row of ``(G'QG + lam I)^-1 G'Q`` (code per deg/s).
    kc : weight of the correction scalar in the increment (code per deg/s).
    c1 : weight of the correction scalar in the one-step prediction.
    """

    a: np.ndarray
    b: np.ndarray
    atil: np.ndarray
    g: np.ndarray
    G: np.ndarray
    F: np.ndarray
    H: np.ndarray
    q: np.ndarray
    eps: np.ndarray
    lam: float
    alpha: float
    k: np.ndarray
    kc: float
    c1: float
    correction: str
    p: int

    @property
    def na1(self) -> int:
        """Number of measured outputs the free response uses (``na + 1``)."""
        return self.F.shape[1]

    @property
    def nb(self) -> int:
        """Number of past increments the free response uses."""
        return self.H.shape[1]


def step_response(a: np.ndarray, b: np.ndarray, p: int) -> np.ndarray:
    """First ``p`` step-response coefficients of ``q^-1 B/A`` (``g_1 = b0``).

    >>> step_response(np.array([1.0, -0.5]), np.array([1.0]), 3).tolist()
    [1.0, 1.5, 1.75]
    """
    na, nb = len(a) - 1, len(b) - 1
    y = np.zeros(p + 1)  # y[0] = y(t) = 0, u(t) steps to 1
    for j in range(1, p + 1):
        acc = sum(b[i] for i in range(nb + 1) if j - 1 - i >= 0)
        acc -= sum(a[i] * y[j - i] for i in range(1, na + 1) if j - i >= 0)
        y[j] = acc
    return y[1:]


def free_response_matrices(a: np.ndarray, b: np.ndarray, p: int) -> tuple[np.ndarray, np.ndarray]:
    """``F`` and ``H`` with ``Y^t = F [y(t)..y(t-na)] + H [du(t-1)..du(t-nb)]``.

    Each predicted output is carried as a row of coefficients over the known
    history while the CARIMA recursion
    ``y(t+j) = -sum atil_i y(t+j-i) + sum b_i du(t+j-1-i)`` runs with zero future
    increments. No stability of the model is assumed.
    """
    atil = np.convolve(a, [1.0, -1.0])
    na1, nb = len(a), len(b) - 1
    n = na1 + nb
    rows: dict[int, np.ndarray] = {}
    for i in range(na1):  # y(t - i) is basis vector i
        rows[-i] = np.eye(n)[i]
    for j in range(1, p + 1):
        r = np.zeros(n)
        for i in range(1, len(atil)):
            r -= atil[i] * rows[j - i] if j - i in rows else 0.0
        for i in range(nb + 1):
            lag = j - 1 - i  # du(t + lag)
            if lag <= -1:
                r[na1 + (-lag - 1)] += b[i]
        rows[j] = r
    M = np.array([rows[j] for j in range(1, p + 1)])
    return M[:, :na1], M[:, na1:]


def design_gpc(a, b, p: int, lam: float, alpha: float, q, eps, correction: str) -> GpcDesign:
    """Design the GPC of the paper's eqs. (10) and (21) for the model ``(a, b)``.

    ``correction`` is one of :data:`CORRECTIONS`. The increment the controller
    applies is ``k (W - Y^t) - kc s`` where the correction scalar ``s`` is the
    current prediction error (``current``, ``weighted``) or its integral
    (``integral``), and the corrected one-step prediction adds ``c1 s``.
    """
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    q = np.asarray(q, dtype=float)
    eps = np.asarray(eps, dtype=float)
    if correction not in CORRECTIONS:
        raise ValueError(f"correction {correction!r} (allowed: {', '.join(CORRECTIONS)})")
    if not 1 <= p <= P_MAX:
        raise ValueError(f"p = {p} (allowed: 1 to {P_MAX})")
    if a[0] != 1.0 or not 1 <= len(a) - 1 <= ORDER_MAX or not 1 <= len(b) <= ORDER_MAX + 1:
        raise ValueError("model: den must start with 1 and have order 1 to 3, num 1 to 4 terms")
    if b[0] == 0.0:
        raise ValueError("model: b0 = 0 makes G singular; the delay is already one sample")
    g = step_response(a, b, p)
    G = np.zeros((p, p))
    for i in range(p):
        G[i, : i + 1] = g[i::-1]
    F, H = free_response_matrices(a, b, p)
    Qm = np.diag(q)
    M = G.T @ Qm @ G + lam * np.eye(p)
    K = np.linalg.solve(M, G.T @ Qm)
    k = K[0].copy()
    if correction == "none":
        kc, c1 = 0.0, 0.0
    elif correction == "current":
        kc, c1 = float(k.sum()), 1.0
    else:
        kc, c1 = float(k @ eps), float(eps[0])
    return GpcDesign(
        a=a,
        b=b,
        atil=np.convolve(a, [1.0, -1.0]),
        g=g,
        G=G,
        F=F,
        H=H,
        q=q,
        eps=eps,
        lam=float(lam),
        alpha=float(alpha),
        k=k,
        kc=kc,
        c1=c1,
        correction=correction,
        p=p,
    )
