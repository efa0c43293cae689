"""The PWM block tick by tick, as the FPGA's registers see it: the reference the HDL is
co-simulated against (``host_tools/fpga``).

Each clock edge starts a tick. At the edge that starts tick ``t`` the block takes the
inputs presented at it (a reset, or a code write with its strobe) and moves to its
state for tick ``t``: the phase ``tau`` of the carrier period (0 .. 2 TBPRD - 1; the
up-down counter is ``tau`` on the way up, ``2 TBPRD - tau`` on the way down), the active
and shadow compare values, and the four gate drives. The rules are those of the emulated
loop (:mod:`gpcemu_emulator.hw_loop`): a write lands in the shadow register as the compare value
:func:`gpcemu_emulator.pwm.cmpa_of` gives; the shadow loads at counter zero (and, with
``load = LOAD_ZERO_PERIOD``, at counter = TBPRD) if it was written at an earlier edge;
the legs follow :func:`gpcemu_emulator.pwm.legs` with the up ramp's compare latched at zero. A
reset restarts the period with the compare of code 0 and drops a pending write.

>>> from gpcemu_emulator.pwm import pwm_setup
>>> p = pwm_setup(100e6, 1e6, 60.0, 0.00375)          # TBPRD 50
>>> ev = run_block(p, 0, 0, 0, 200, np.array([10]), np.array([4000]), np.zeros(0, np.int64))
>>> loads = ev.loads[ev.loads[:, 0] > 0]
>>> loads[0].tolist()                                   # loaded at the next zero, tick 100
[100, 19]
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from gpcemu_emulator.names import LOAD_ZERO_PERIOD
from gpcemu_emulator.pwm import LEG_HIGH, LEG_LOW, PwmSetup, cmpa_of, legs
from gpcemu_firmware.jit import inline, kernel


class BlockEvents(NamedTuple):
    """What the block did: rows ``(tick, a_hi, a_lo, b_hi, b_lo)`` where the gates change
    (and at tick 0), rows ``(tick, active compare)`` where the active compare changes
    (and at tick 0); likewise for the shadow register."""

    gates: np.ndarray
    loads: np.ndarray
    shadows: np.ndarray  # rows (tick, shadow compare) where it changes (and at tick 0)


@inline()
def _drive(state):
    """``(high switch, low switch)`` of a leg state."""
    return (1 if state == LEG_HIGH else 0), (1 if state == LEG_LOW else 0)


@kernel()
def _run(
    tb,
    gain,
    shift,
    offset,
    db,
    modulation,
    load,
    n_ticks,
    w_tick,
    w_code,
    r_tick,
    gates_out,
    loads_out,
    shadows_out,
):
    czero = cmpa_of(0, tb, gain, shift, offset)
    tau = 0
    active = shadow = cmp_up = czero
    pending = False
    wi = ri = 0
    ng = nl = 0
    last = -1
    last_active = -1
    last_shadow = -1
    ns = 0
    for t in range(n_ticks):
        rst = t == 0
        while ri < r_tick.size and r_tick[ri] <= t:
            rst = rst or r_tick[ri] == t
            ri += 1
        wr = False
        code = 0
        while wi < w_tick.size and w_tick[wi] <= t:
            if w_tick[wi] == t:
                wr = True
                code = w_code[wi]
            wi += 1
        if rst:
            tau = 0
            active = shadow = cmp_up = czero
            pending = False
        else:
            tau = 0 if tau == 2 * tb - 1 else tau + 1
            if tau == 0 and pending:
                active = shadow
                pending = False
            if load == LOAD_ZERO_PERIOD and tau == tb and pending:
                active = shadow
                pending = False
            if tau == 0:
                cmp_up = active
            if wr:
                shadow = cmpa_of(code, tb, gain, shift, offset)
                pending = True
        sa, sb = legs(tau, cmp_up, active, tb, db, modulation)
        ah, al = _drive(sa)
        bh, bl = _drive(sb)
        g = ah * 8 + al * 4 + bh * 2 + bl
        if g != last:
            gates_out[ng, 0], gates_out[ng, 1], gates_out[ng, 2] = t, ah, al
            gates_out[ng, 3], gates_out[ng, 4] = bh, bl
            ng += 1
            last = g
        if active != last_active:
            loads_out[nl, 0], loads_out[nl, 1] = t, active
            nl += 1
            last_active = active
        if shadow != last_shadow:
            shadows_out[ns, 0], shadows_out[ns, 1] = t, shadow
            ns += 1
            last_shadow = shadow
    return ng, nl, ns


def run_block(
    p: PwmSetup,
    dead_band_ticks: int,
    modulation: int,
    load: int,
    n_ticks: int,
    write_ticks: np.ndarray,
    write_codes: np.ndarray,
    reset_ticks: np.ndarray,
) -> BlockEvents:
    """Run the block for ``n_ticks`` with code writes at ``write_ticks`` (sorted) and
    resets at ``reset_ticks`` (sorted; tick 0 is always a reset)."""
    per = 2 * p.tbprd
    cap = 16 * (n_ticks // per + 2) + 8 * (write_ticks.size + reset_ticks.size)
    gates = np.zeros((cap, 5), np.int64)
    loads = np.zeros((n_ticks // p.tbprd + 2 + reset_ticks.size + 1, 2), np.int64)
    shadows = np.zeros((write_ticks.size + reset_ticks.size + 2, 2), np.int64)
    ng, nl, ns = _run(
        p.tbprd,
        p.map.gain,
        p.map.shift,
        p.map.offset,
        dead_band_ticks,
        modulation,
        load,
        n_ticks,
        np.asarray(write_ticks, np.int64),
        np.asarray(write_codes, np.int64),
        np.asarray(reset_ticks, np.int64),
        gates,
        loads,
        shadows,
    )
    return BlockEvents(gates[:ng].copy(), loads[:nl].copy(), shadows[:ns].copy())
