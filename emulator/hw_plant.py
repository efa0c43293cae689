"""The motor and gyro as one linear system, and its exact transition tables per tick.

State ``x = [i (A), w (rad/s), g (deg/s), g' (deg/s^2)]``, inputs
``u = [V (V), T_load (N m), base rate (deg/s)]`` with ``T_load = M_d + T_c sign(w)``:

    di/dt  = (V - R i - K_E w) / L
    dw/dt  = (K_T i - B w - T_load) / J
    dg/dt  = g'
    dg'/dt = wn^2 (w 180/pi + base - g) - 2 zeta wn g'

Between switching instants every input is constant, so ``x(t + n ticks) =
Phi(n) x(t) + Gamma(n) u`` exactly; since switching instants are whole clock ticks, the
tables ``Phi(n)``, ``Gamma(n)`` for ``n = 0 .. one carrier period`` make every segment
one table look-up. With the gyro bandwidth 0 the gyro is ideal and ``g`` unused.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.linalg import expm

from gpcemu_emulator.gyro import GyroParams
from gpcemu_emulator.motor import MotorParams
from gpcemu_firmware.jit import kernel

R2D = 180.0 / math.pi
ANCHOR_TICKS = 5000
"""Composed spans are re-anchored on the exact exponential every this many ticks, so a
long carrier period (a 1 kHz carrier is 100,000 ticks at 100 MHz) does not accumulate the
rounding of 100,000 products; tables of up to 5000 ticks (the paper's 20 kHz) are the
plain composition."""
DRIFT_MAX = 1e-9
"""The largest relative difference between the composed span of a whole period and its own
exponential: past it the tables are not exact enough to call the plant exact."""
N_STATE = 4
N_INPUT = 3


class TickTableError(ValueError):
    """A plant whose tick tables cannot be composed exactly (too stiff for the tick)."""


def system(m: MotorParams, g: GyroParams) -> tuple[np.ndarray, np.ndarray]:
    """The continuous ``(A, B)``."""
    a = np.zeros((N_STATE, N_STATE))
    b = np.zeros((N_STATE, N_INPUT))
    a[0, 0], a[0, 1], b[0, 0] = -m.r_ohm / m.l_h, -m.k_e / m.l_h, 1.0 / m.l_h
    a[1, 0], a[1, 1], b[1, 1] = m.k_t / m.j_kgm2, -m.viscous_nms / m.j_kgm2, -1.0 / m.j_kgm2
    if g.bandwidth_hz > 0:
        wn = 2.0 * math.pi * g.bandwidth_hz
        a[2, 3] = 1.0
        a[3, 1], a[3, 2], a[3, 3] = wn * wn * R2D, -wn * wn, -2.0 * g.damping * wn
        b[3, 2] = wn * wn
    return a, b


@kernel(
    "void(float64[:, ::1], float64[:, ::1], float64[:, :, ::1], float64[:, :, ::1], int64, int64)",
)
def _compose(phi1, gam1, phi, gam, n0, n1):
    """``Phi[n+1] = Phi[1] Phi[n]``, ``Gamma[n+1] = Phi[1] Gamma[n] + Gamma[1]`` for
    ``n = n0 .. n1-1``. Compiled, with ``np.dot`` (the BLAS ``dgemm`` that numpy's ``@``
    calls too), so the tables are bit for bit those of the same loop in numpy, 7x faster
    (a plain triple loop is faster still but rounds differently)."""
    for n in range(n0, n1):
        phi[n + 1] = np.dot(phi1, phi[n])
        gam[n + 1] = np.dot(phi1, gam[n]) + gam1


def tick_tables(
    a: np.ndarray, b: np.ndarray, tick_s: float, n_max: int
) -> tuple[np.ndarray, np.ndarray]:
    """``Phi[n] = e^(A n tick)`` and ``Gamma[n] = int_0^(n tick) e^(A s) ds B`` for
    ``n = 0..n_max``. One tick is the exact matrix exponential; longer spans compose it
    (``Phi[n+1] = Phi[1] Phi[n]``, ``Gamma[n+1] = Phi[1] Gamma[n] + Gamma[1]``), from the
    exact exponential again every :data:`ANCHOR_TICKS`; the span of a whole period is
    checked against its own exponential."""
    m = np.zeros((N_STATE + N_INPUT, N_STATE + N_INPUT))
    m[:N_STATE, :N_STATE] = a
    m[:N_STATE, N_STATE:] = b
    e1 = expm(m * tick_s)
    phi1 = np.ascontiguousarray(e1[:N_STATE, :N_STATE])
    gam1 = np.ascontiguousarray(e1[:N_STATE, N_STATE:])
    phi = np.empty((n_max + 1, N_STATE, N_STATE))
    gam = np.empty((n_max + 1, N_STATE, N_INPUT))
    phi[0], gam[0] = np.eye(N_STATE), 0.0
    for n0 in range(0, n_max, ANCHOR_TICKS):
        if n0 > 0:  # re-anchor on the exact exponential
            en = expm(m * tick_s * n0)
            phi[n0], gam[n0] = en[:N_STATE, :N_STATE], en[:N_STATE, N_STATE:]
        _compose(phi1, gam1, phi, gam, n0, min(n0 + ANCHOR_TICKS, n_max))
    en = expm(m * tick_s * n_max)
    err = np.abs(phi[n_max] - en[:N_STATE, :N_STATE]).max() / max(1.0, np.abs(en).max())
    if not err < DRIFT_MAX:  # a NaN too
        raise TickTableError(
            f"the exact transition tables drift by {err:.3g} over a carrier period "
            f"(allowed: {DRIFT_MAX:g})"
        )
    return np.ascontiguousarray(phi), np.ascontiguousarray(gam)
