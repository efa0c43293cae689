"""The fastest rate a configured plant can reach: a slow, obvious reference for the tests.

A linear plant driven from rest by inputs bounded by ``|u| <= U`` has
``|y(t)| <= U * integral |h|`` (the L1 norm of its impulse response ``h``); the bound is
attained by the worst input, so no controller, however wrong, drives the plant beyond it.

* the ideal plant, ``K / (a2 s^2 + a1 s + 1)`` in deg/s per code, driven by the code
  (at most the controller's ``u_max_v`` in codes, one code of rounding included);
* the emulated motor, from the bridge voltage and the load torque (``|M_d| + T_c``: the
  Coulomb friction only ever brakes, which the bound counts as a torque of either sign),
  to the rate relative to the base. The bridge applies the bus itself during each
  on-time, so the voltage is split into its mean over each carrier period ``T`` (at most
  the code's volts, plus a compare tick's share of the bus for the map's rounding and
  four dead bands' for the diodes, and at most the bus, or the sag's bus) and a ripple of
  zero mean over every period (at most the bus plus that mean). The mean is bounded as
  any input; the ripple's response, since each period's ripple integrates to zero, by
  ``T (2 TV(h) + |h(0)|)`` times its size (``TV``: the total variation of ``h``, the L1
  norm of ``h'``). A plant whose poles reach toward the carrier follows the pulses, not
  their mean: viscous friction of 27422 N m s puts a pole at 2.9 kHz, and a code of 1 V
  then drives the rate 2 % past the bound of the mean alone (hypothesis found it).

The L1 norm is integrated on a grid from the eigen-decomposition of ``A``; a small margin
covers the trapezoid rule.
"""

from __future__ import annotations

import math

import numpy as np

from gpcemu.core.build import pwm
from gpcemu.core.hardware_rules import motor_params
from gpcemu.core.model import plant_tf
from gpcemu.core.schema import Config
from gpcemu_emulator.gyro import GyroParams
from gpcemu_emulator.hw_plant import R2D, system

CODE_MAX = 32767
MARGIN = 1.02


def l1_norm(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> float:
    """``integral_0^inf |c e^(A t) b| dt`` of a stable ``A``."""
    lam, v = np.linalg.eig(a)
    if np.linalg.cond(v) > 1e8:  # (nearly) repeated poles: split them a little
        a = a + np.diag(np.linspace(0.0, 1e-6, a.shape[0])) * np.abs(np.diag(a)).max()
        lam, v = np.linalg.eig(a)
    assert np.all(np.real(lam) < 0), lam
    left, right = c @ v, np.linalg.solve(v, b)
    fast, slow = np.abs(lam).max(), np.abs(np.real(lam)).min()
    t = np.concatenate(
        [np.linspace(0.0, 50.0 / fast, 20_001), np.geomspace(50.0 / fast, 60.0 / slow, 400_001)]
    )
    h = (np.exp(np.outer(t, lam)) @ (left * right)).real
    return float(np.trapezoid(np.abs(h), t))


def rate_bound_dps(cfg: Config) -> float:
    """The largest ``|rate_plant_dps|`` the configured plant can reach from rest."""
    c = cfg.controller
    code_max = min(CODE_MAX, math.floor(c.u_max_v / c.volts_per_code) + 1)
    if cfg.sim.plant == "ideal":
        gain, a2, a1 = plant_tf(cfg)
        a = np.array([[0.0, 1.0], [-1.0 / a2, -a1 / a2]])
        return MARGIN * code_max * l1_norm(a, np.array([0.0, gain / a2]), np.array([1.0, 0.0]))
    m = motor_params(cfg)
    a, b = system(m, GyroParams(0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0))
    a, b = a[:2, :2], b[:2, :2]
    bus = max(cfg.pwm.bus_v, cfg.faults.bus_sag_v)
    tick_v = bus / pwm(cfg).tbprd
    v_mean = min(bus, code_max * c.volts_per_code + (1 + 4 * cfg.pwm.dead_band_ticks) * tick_v)
    t_max = abs(m.disturbance_nm) + m.coulomb_nm
    w = np.array([0.0, 1.0])
    per_v, per_nm = l1_norm(a, b[:, 0], w), l1_norm(a, b[:, 1], w)
    tv = l1_norm(a, a @ b[:, 0], w)  # the total variation of the voltage's response
    per_ripple_v = (2.0 * tv + abs(float(w @ b[:, 0]))) / cfg.pwm.carrier_hz
    ripple = (bus + v_mean) * per_ripple_v
    return MARGIN * R2D * (v_mean * per_v + ripple + t_max * per_nm)
