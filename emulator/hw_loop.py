"""The emulated closed loop, compiled whole: DSP ISR, FPGA PWM, H-bridge, motor, gyro.

Time runs in FPGA clock ticks. Each control period (1 ms) starts at a counter zero and
holds ``K`` carrier periods of ``2 TBPRD`` ticks. In each:

* at counter zero (and at counter = period, if so configured) the shadow compare
  value is loaded if the DSP wrote it strictly before that instant;
* the H-bridge legs switch where the counter crosses the active compare value; the
  motor and gyro advance exactly across each constant-voltage segment (tick tables of
  ``gpcemu_emulator.hw_plant``);
* at the gyro's sample instant (``sample_ticks`` after the ISR starts) the ISR reads
  the gyro, runs the controller and writes the code to the FPGA ``latency_ticks`` later.

A carrier period with one compare value and no instant inside it takes one of two
tabulated paths (:mod:`gpcemu_emulator.hw_segments`): without a dead band or Coulomb friction it
is one affine map ``x <- Phi(P) x + v(CMPA) + Gamma(P) [0, 0, base]``; with a dead band
its segments are read from the table of its compare value and stepped (the same
arithmetic as deriving them). Every other period (a sample or a write inside it, a
recorded one, friction) is advanced segment by segment.

The compiled loop keeps the plant state in registers, the controller's step inlined, and
every array it touches unpacked from its named tuples once per call, so that no
reference count is taken per period or per ISR (``tests/emulator/test_hw_loop_ir.py``
proves it from the compiled code). It carries its state in a :class:`LoopState`, so a
long run can be advanced in consecutive calls on consecutive slices of its inputs with
the same result.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from gpcemu_emulator.controller import isr
from gpcemu_emulator.hw_segments import R2D, advance, affine, bridge_volts, load_torque
from gpcemu_emulator.names import LOAD_ZERO_PERIOD
from gpcemu_emulator.pwm import cmpa_of
from gpcemu_firmware.jit import kernel

WINDOW_COLUMNS = ("t_s", "bridge_v", "current_a", "rate_dps", "duty")
WINDOW_ROWS_PER_PERIOD = 12  # at most 10 segments a period: unipolar, dead band, a sample split


class LoopParams(NamedTuple):
    """The emulated hardware as the compiled loop reads it (integers in clock ticks)."""

    tbprd: int  # counter period: a carrier period is 2 tbprd ticks
    periods_per_control: int  # carrier periods per control period
    cmp_gain: int  # the compare map (gpcemu_emulator.pwm.cmpa_of): ticks per code in Q(cmp_shift)
    cmp_shift: int
    cmp_offset: int
    modulation: int  # gpcemu_emulator.names.BIPOLAR or UNIPOLAR
    load: int  # gpcemu_emulator.names.LOAD_ZERO or LOAD_ZERO_PERIOD
    dead_band_ticks: int
    sample_ticks: int  # gyro sample (and ISR) after the control period's start
    latency_ticks: int  # from the sample to the code's write
    gyro_filter: bool  # the gyro's second-order dynamics are on
    friction_substep_ticks: int  # Coulomb friction: the sign is taken this often
    win_start: int  # carrier periods [win_start, win_end) are recorded
    win_end: int
    bus_v: float
    coulomb_nm: float
    disturbance_nm: float
    bias_dps: float
    lsb_dps: float  # 0: no quantisation
    tick_s: float
    tabulate: bool = True  # whole periods from the segment tables (False: derive them)


class HwTraces(NamedTuple):
    """Per-control-period traces of an emulated run."""

    meas_dps: np.ndarray  # the gyro's reading the controller was given
    inertial_dps: np.ndarray  # the platform's inertial rate at the sample
    plant_dps: np.ndarray  # the motor's rate relative to the base
    current_a: np.ndarray  # armature current at the sample
    code: np.ndarray  # the code the ISR wrote
    pred_dps: np.ndarray  # the controller's one-step prediction
    corr_dps: np.ndarray  # its correction scalar

    @classmethod
    def empty(cls, n: int) -> HwTraces:
        return cls(*(np.zeros(n) for _ in cls._fields))


GYRO_OK, GYRO_HOLD, GYRO_REPLACE, GYRO_ADD = range(4)
"""Fault modes of the gyro's output in a control period: as measured, the last output
held (dropout), replaced by a value (stuck, saturated), a value added (spike, bias step)."""


class Faults(NamedTuple):
    """Faults per control period (every array empty: no fault configured)."""

    gyro_mode: np.ndarray  # int64[n]: GYRO_*
    gyro_value: np.ndarray  # float64[n], deg/s
    skip_write: np.ndarray  # bool[n]: the ISR overran, its write to the FPGA is missed
    bus_v: np.ndarray  # float64[n]: the bus voltage over the control period

    @classmethod
    def none(cls) -> Faults:
        return cls(np.zeros(0, np.int64), np.zeros(0), np.zeros(0, np.bool_), np.zeros(0))


class LoopState(NamedTuple):
    """What the loop carries from one control period to the next."""

    x: np.ndarray  # float64[4]: current A, motor rate rad/s, gyro g deg/s, g' deg/s^2
    regs: np.ndarray  # int64[6]: REG_* below
    y_last: np.ndarray  # float64[1]: the gyro's last output (what a dropout holds)

    @classmethod
    def new(cls, cmpa_zero: int) -> LoopState:
        regs = np.zeros(N_REGS, dtype=np.int64)
        regs[REG_ACTIVE] = regs[REG_SHADOW] = cmpa_zero
        return cls(np.zeros(4), regs, np.zeros(1))


REG_ACTIVE, REG_SHADOW, REG_PENDING, REG_T_WRITE, REG_ROWS, REG_PERIOD = range(6)
"""Active and shadow compare, a write not yet loaded, its tick, window rows written,
control periods run so far."""
N_REGS = 6


@kernel()
def run_emulated(prm, phi, gam, tabs, ctrl, st, sp, base_carrier, noise, faults, out, win, sil):
    """Run ``len(sp)`` control periods from state ``st``, writing ``out`` and ``win``.

    ``prm`` a :class:`LoopParams`; ``phi``, ``gam`` the tick tables; ``tabs`` their
    :class:`gpcemu_emulator.hw_segments.PeriodTables`; ``ctrl`` an
    :class:`gpcemu_emulator.controller.Controller`; ``st`` a :class:`LoopState`, advanced in
    place; ``base_carrier`` one base rate per carrier period (empty: the base is still);
    ``noise`` the gyro's noise per control period (empty: none); ``faults`` a
    :class:`Faults`; ``sil`` as in :func:`gpcemu_emulator.controller.isr`. One compiled
    loop per arithmetic and law (the controller's types).
    """
    tb = prm.tbprd
    per = 2 * tb
    k_per = prm.periods_per_control
    ctrl_ticks = per * k_per
    ks, s_in = prm.sample_ticks // per, prm.sample_ticks % per
    tc, md = prm.coulomb_nm, prm.disturbance_nm
    one_map = prm.dead_band_ticks == 0 and tc == 0.0  # a whole period as one affine map
    zero_period = prm.load == LOAD_ZERO_PERIOD
    x, regs, y_last = st
    gyro_mode, gyro_value, skip_write, bus_v = faults
    with_faults = gyro_mode.size > 0
    seg_n, seg_m, seg_legs, vtab = tabs
    cst, cprm, cqs, cqp, rate_frac = ctrl
    meas_dps, inertial_dps, plant_dps, current_a, code_out, pred_dps, corr_dps = out
    moving_base = base_carrier.size > 0
    recording = prm.win_end > prm.win_start
    marks = np.zeros(16, dtype=np.int64)
    # one whole period's map and its base-rate column, held in registers
    p00, p01, p02, p03 = phi[per, 0, 0], phi[per, 0, 1], phi[per, 0, 2], phi[per, 0, 3]
    p10, p11, p12, p13 = phi[per, 1, 0], phi[per, 1, 1], phi[per, 1, 2], phi[per, 1, 3]
    p20, p21, p22, p23 = phi[per, 2, 0], phi[per, 2, 1], phi[per, 2, 2], phi[per, 2, 3]
    p30, p31, p32, p33 = phi[per, 3, 0], phi[per, 3, 1], phi[per, 3, 2], phi[per, 3, 3]
    g0, g1, g2, g3 = gam[per, 0, 2], gam[per, 1, 2], gam[per, 2, 2], gam[per, 3, 2]
    x0, x1, x2, x3 = x[0], x[1], x[2], x[3]
    active, shadow = regs[REG_ACTIVE], regs[REG_SHADOW]
    pending, t_write = regs[REG_PENDING] != 0, regs[REG_T_WRITE]
    nrec = regs[REG_ROWS]
    n0 = regs[REG_PERIOD]
    for n in range(sp.size):
        t_ms = (n0 + n) * ctrl_ticks
        vbus = bus_v[n] if with_faults else prm.bus_v
        sagged = vbus != prm.bus_v
        for k in range(k_per):
            ps = t_ms + k * per
            pidx = n * k_per + k
            base = base_carrier[pidx] if moving_base else 0.0
            if pending and t_write < ps:
                active = shadow
                pending = False
            rec = recording and prm.win_start <= (n0 * k_per + pidx) < prm.win_end
            cu = active
            mid = zero_period and pending and t_write < ps + tb
            cd = shadow if mid else active
            a = 0
            if k == ks:  # the ISR: sample, control, write
                if s_in > 0:
                    x0, x1, x2, x3, nrec = advance(
                        x0,
                        x1,
                        x2,
                        x3,
                        0,
                        s_in,
                        cu,
                        cd,
                        prm,
                        phi,
                        gam,
                        tc,
                        md,
                        base,
                        marks,
                        win,
                        nrec,
                        ps,
                        rec,
                        vbus,
                    )
                # the gyro's output: its filtered (or the inertial) rate, bias, noise,
                # quantisation, then the period's fault (written out here, not in a
                # helper: an inlined helper taking arrays costs reference counts)
                inertial = x1 * R2D + base
                y = (x2 if prm.gyro_filter else inertial) + prm.bias_dps
                if noise.size > 0:
                    y += noise[n]
                if prm.lsb_dps > 0.0:
                    y = prm.lsb_dps * np.floor(y / prm.lsb_dps + 0.5)
                if with_faults:
                    mode = gyro_mode[n]
                    if mode == GYRO_HOLD:
                        y = y_last[0]
                    elif mode == GYRO_REPLACE:
                        y = gyro_value[n]
                    elif mode == GYRO_ADD:
                        y += gyro_value[n]
                    y_last[0] = y
                # the controller: its step chosen by the arrays' type when the loop compiles
                code_f, pred, corr = isr(cst, cprm, cqs, cqp, rate_frac, y, sp[n], sil, n0 + n)
                code = int(code_f)
                meas_dps[n] = y
                inertial_dps[n] = inertial
                plant_dps[n] = x1 * R2D
                current_a[n] = x0
                code_out[n] = code
                pred_dps[n] = pred
                corr_dps[n] = corr
                if not (with_faults and skip_write[n]):  # an overrun misses the write
                    shadow = cmpa_of(code, tb, prm.cmp_gain, prm.cmp_shift, prm.cmp_offset)
                    pending = True
                    t_write = ps + s_in + prm.latency_ticks
                    if s_in < tb:
                        mid = zero_period and t_write < ps + tb
                        cd = shadow if mid else active
                a = s_in
            whole = a == 0 and tc == 0.0 and not rec and cu == cd  # nothing inside it
            if whole and one_map and not sagged:
                y0 = p00 * x0 + p01 * x1 + p02 * x2 + p03 * x3
                y1 = p10 * x0 + p11 * x1 + p12 * x2 + p13 * x3
                y2 = p20 * x0 + p21 * x1 + p22 * x2 + p23 * x3
                y3 = p30 * x0 + p31 * x1 + p32 * x2 + p33 * x3
                x0 = y0 + vtab[cu, 0] + g0 * base
                x1 = y1 + vtab[cu, 1] + g1 * base
                x2 = y2 + vtab[cu, 2] + g2 * base
                x3 = y3 + vtab[cu, 3] + g3 * base
            elif whole and prm.tabulate:
                for s in range(seg_n[cu]):
                    volts = bridge_volts(seg_legs[cu, s, 0], seg_legs[cu, s, 1], x0, vbus)
                    tl = load_torque(md, tc, x1)
                    x0, x1, x2, x3 = affine(x0, x1, x2, x3, phi, gam, seg_m[cu, s], volts, tl, base)
            else:
                x0, x1, x2, x3, nrec = advance(
                    x0,
                    x1,
                    x2,
                    x3,
                    a,
                    per,
                    cu,
                    cd,
                    prm,
                    phi,
                    gam,
                    tc,
                    md,
                    base,
                    marks,
                    win,
                    nrec,
                    ps,
                    rec,
                    vbus,
                )
            if mid:
                active = shadow
                pending = False
    x[0], x[1], x[2], x[3] = x0, x1, x2, x3
    regs[REG_ACTIVE], regs[REG_SHADOW] = active, shadow
    regs[REG_PENDING], regs[REG_T_WRITE] = 1 if pending else 0, t_write
    regs[REG_ROWS] = nrec
    regs[REG_PERIOD] = n0 + sp.size
