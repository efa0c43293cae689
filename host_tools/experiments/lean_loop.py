"""The yardstick of the emulated loop's speed: a lean kernel of the same physics and the
same firmware step, written for speed alone, and the arithmetic floor under both.

:func:`lean_run` does what :func:`gpcemu_emulator.hw_loop.run_emulated` does for the
configurations the bench runs (bipolar PWM loaded at zero, the gyro sampled at the
control period's start, no faults, no friction, nothing recorded), and nothing else: the
plant state in four locals, the period map's 16 coefficients in locals, one affine map
per carrier period from the compare-value table (no dead band) or the tabulated
segments (dead band), the same compiled firmware step (the clamp step of any
arithmetic: Q format, float32, float64, picked by its arrays). It is checked, run by run, to
give the project's traces exactly; the bench reports the project's real-time factor as a
fraction of the lean kernel's.

:func:`floor_run` is the plant arithmetic alone: the same per-period maps at a fixed
compare value, no ISR, no step: the serial chain of floating-point operations every
emulation of this plant at this resolution has to do.
"""

from __future__ import annotations

import numpy as np
from numba import types
from numba.extending import overload

from gpcemu_emulator.controller import Controller, to_rate_word
from gpcemu_emulator.hw_segments import R2D, affine, bridge_volts
from gpcemu_emulator.names import BIPOLAR, LOAD_ZERO
from gpcemu_emulator.pwm import cmpa_of
from gpcemu_firmware import layout as L
from gpcemu_firmware.gpc_step import gpc_step
from gpcemu_firmware.gpc_step_f32 import gpc_step_f32
from gpcemu_firmware.gpc_step_f64 import gpc_step_f64
from gpcemu_firmware.jit import kernel


def firmware_arrays(ctrl: Controller) -> tuple[np.ndarray, np.ndarray]:
    """The state and parameter arrays of ``ctrl``'s firmware (the clamp step's), the
    lean kernel's ``st`` and ``fw``: their type picks the arithmetic."""
    if ctrl.st is None or ctrl.qp is not None:
        raise ValueError("lean kernel: a firmware's clamp step only")
    return ctrl.st, ctrl.prm


def _step(st, fw, y_dps, sp_dps, scale):
    """The code of one step of the firmware whose arrays are ``st``, ``fw``, fed as the
    project's loop feeds it (Q format: rate words of ``scale``; float32: the rates
    rounded to single; float64: as they are)."""


@overload(_step, inline="always")
def _step_of(st, fw, y_dps, sp_dps, scale):
    if isinstance(st.dtype, types.Integer):

        def fixed(st, fw, y_dps, sp_dps, scale):
            return int(gpc_step(st, fw, to_rate_word(y_dps, scale), to_rate_word(sp_dps, scale)))

        return fixed
    if st.dtype == types.float32:

        def single(st, fw, y_dps, sp_dps, scale):
            return int(gpc_step_f32(st, fw, np.float32(y_dps), np.float32(sp_dps)))

        return single

    def double(st, fw, y_dps, sp_dps, scale):
        return int(gpc_step_f64(st, fw, y_dps, sp_dps))

    return double


def supported(prm) -> str | None:
    """Why the lean kernel cannot run loop parameters ``prm``, or None."""
    if prm.modulation != BIPOLAR or prm.load != LOAD_ZERO:
        return "bipolar PWM loaded at zero only"
    if prm.sample_ticks != 0 or prm.coulomb_nm != 0.0 or prm.win_end > prm.win_start:
        return "sample at the period start, no friction, no recorded window only"
    if prm.latency_ticks >= 2 * prm.tbprd or prm.periods_per_control < 2:
        return "a write within the first of two or more carrier periods only"
    return None


@kernel()
def lean_run(prm, phi, gam, tabs, st, fw, rate_frac, sp, base_carrier, noise, meas, code_out):
    """The closed loop of ``prm`` (see :func:`supported`) from rest, under the firmware
    whose state and parameters are ``st``, ``fw`` (:func:`firmware_arrays`: Q format,
    float32 or float64)."""
    tb = prm.tbprd
    per = 2 * tb
    k_per = prm.periods_per_control
    seg_n, seg_m, seg_legs, vtab = tabs
    one_map = prm.dead_band_ticks == 0
    vbus = prm.bus_v
    md = prm.disturbance_nm
    scale = float(1 << rate_frac)
    moving = base_carrier.size > 0
    p00, p01, p02, p03 = phi[per, 0, 0], phi[per, 0, 1], phi[per, 0, 2], phi[per, 0, 3]
    p10, p11, p12, p13 = phi[per, 1, 0], phi[per, 1, 1], phi[per, 1, 2], phi[per, 1, 3]
    p20, p21, p22, p23 = phi[per, 2, 0], phi[per, 2, 1], phi[per, 2, 2], phi[per, 2, 3]
    p30, p31, p32, p33 = phi[per, 3, 0], phi[per, 3, 1], phi[per, 3, 2], phi[per, 3, 3]
    g0, g1, g2, g3 = gam[per, 0, 2], gam[per, 1, 2], gam[per, 2, 2], gam[per, 3, 2]
    x0 = x1 = x2 = x3 = 0.0
    active = cmpa_of(0, tb, prm.cmp_gain, prm.cmp_shift, prm.cmp_offset)
    shadow = active
    for n in range(sp.size):
        for k in range(k_per):
            base = base_carrier[n * k_per + k] if moving else 0.0
            if k == 0:
                y = (x2 if prm.gyro_filter else x1 * R2D + base) + prm.bias_dps
                if noise.size > 0:
                    y += noise[n]
                if prm.lsb_dps > 0.0:
                    y = prm.lsb_dps * np.floor(y / prm.lsb_dps + 0.5)
                code = _step(st, fw, y, sp[n], scale)
                meas[n] = y
                code_out[n] = code
                shadow = cmpa_of(code, tb, prm.cmp_gain, prm.cmp_shift, prm.cmp_offset)
            elif k == 1:
                active = shadow  # loaded at the zero after the write
            c = active
            if one_map:
                y0 = p00 * x0 + p01 * x1 + p02 * x2 + p03 * x3
                y1 = p10 * x0 + p11 * x1 + p12 * x2 + p13 * x3
                y2 = p20 * x0 + p21 * x1 + p22 * x2 + p23 * x3
                y3 = p30 * x0 + p31 * x1 + p32 * x2 + p33 * x3
                x0 = y0 + vtab[c, 0] + g0 * base
                x1 = y1 + vtab[c, 1] + g1 * base
                x2 = y2 + vtab[c, 2] + g2 * base
                x3 = y3 + vtab[c, 3] + g3 * base
            else:
                for s in range(seg_n[c]):
                    volts = bridge_volts(seg_legs[c, s, 0], seg_legs[c, s, 1], x0, vbus)
                    x0, x1, x2, x3 = affine(
                        x0, x1, x2, x3, phi, gam, seg_m[c, s], volts, md + 0.0, base
                    )
    return st[L.ST_SAT]


@kernel()
def floor_run(prm, phi, gam, tabs, n_periods, c):
    """``n_periods`` carrier periods of the plant alone at compare value ``c``, with the
    lean kernel's arithmetic."""
    per = 2 * prm.tbprd
    seg_n, seg_m, seg_legs, vtab = tabs
    p00, p01, p02, p03 = phi[per, 0, 0], phi[per, 0, 1], phi[per, 0, 2], phi[per, 0, 3]
    p10, p11, p12, p13 = phi[per, 1, 0], phi[per, 1, 1], phi[per, 1, 2], phi[per, 1, 3]
    p20, p21, p22, p23 = phi[per, 2, 0], phi[per, 2, 1], phi[per, 2, 2], phi[per, 2, 3]
    p30, p31, p32, p33 = phi[per, 3, 0], phi[per, 3, 1], phi[per, 3, 2], phi[per, 3, 3]
    x0 = x1 = x2 = x3 = 0.0
    if prm.dead_band_ticks == 0:
        v0, v1, v2, v3 = vtab[c, 0], vtab[c, 1], vtab[c, 2], vtab[c, 3]
        for _ in range(n_periods):
            y0 = p00 * x0 + p01 * x1 + p02 * x2 + p03 * x3
            y1 = p10 * x0 + p11 * x1 + p12 * x2 + p13 * x3
            y2 = p20 * x0 + p21 * x1 + p22 * x2 + p23 * x3
            y3 = p30 * x0 + p31 * x1 + p32 * x2 + p33 * x3
            x0, x1, x2, x3 = y0 + v0, y1 + v1, y2 + v2, y3 + v3
    else:
        for _ in range(n_periods):
            for s in range(seg_n[c]):
                volts = bridge_volts(seg_legs[c, s, 0], seg_legs[c, s, 1], x0, prm.bus_v)
                x0, x1, x2, x3 = affine(
                    x0, x1, x2, x3, phi, gam, seg_m[c, s], volts, prm.disturbance_nm, 0.0
                )
    return x0 + x1 + x2 + x3
