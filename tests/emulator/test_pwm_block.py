"""The tick-exact block model (the HDL's reference) agrees with the emulated loop."""

from __future__ import annotations

import numpy as np
import pytest

from gpcemu.core.build import hardware
from gpcemu.core.config import resolve
from gpcemu_emulator.names import LOAD_MODES, MODULATIONS
from gpcemu_emulator.pwm import LEG_DEAD, LEG_HIGH
from gpcemu_emulator.pwm_block import run_block
from gpcemu_testing.open_loop import open_loop


def leg_volts(hi: int, lo: int, i_out: float, vbus: float) -> float:
    """A leg's voltage from its drives; in dead time the diode decides (as the loop)."""
    state = LEG_HIGH if hi else (LEG_DEAD if not lo else 0)
    if state == LEG_HIGH:
        return vbus
    if state == 0:
        return 0.0
    return 0.0 if i_out > 0 else vbus if i_out < 0 else 0.5 * vbus


@pytest.mark.parametrize(
    "modulation,load,db,write_us",
    [
        ("bipolar", "zero", 0, (0.5, 0.26)),  # the write lands on a down ramp
        ("unipolar", "zero_period", 3, (0.1, 0.2)),  # on an up ramp: loaded at the period
        ("bipolar", "zero_period", 5, (0.1, 0.39)),  # the tick before the period instant
        ("unipolar", "zero_period", 4, (0.1, 0.4)),  # at it: loaded at the next zero
    ],
)
def test_block_model_equals_the_emulated_loop(modulation, load, db, write_us):
    cfg = resolve(
        overrides=[
            "pwm.carrier_hz=1e6",
            f"pwm.modulation='{modulation}'",
            f"pwm.load='{load}'",
            f"pwm.dead_band_ticks={db}",
            "sim.ts_s=0.0001",
            f"dsp.latency_us={write_us[1]}",
            f"gyro.sample_offset_us={write_us[0]}",
        ]
    )
    hw = hardware(cfg)
    p = hw.pwm
    rng = np.random.default_rng(5)
    codes = rng.integers(-12000, 12001, 40)
    k = p.periods_per_control
    run = open_loop(hw, codes, window=(0, 40 * k))
    ctrl_ticks = k * p.period_ticks
    lp = hw.loop_params()
    writes = np.arange(codes.size) * ctrl_ticks + lp.sample_ticks + lp.latency_ticks
    ev = run_block(
        p,
        db,
        MODULATIONS.index(modulation),
        LOAD_MODES.index(load),
        40 * ctrl_ticks,
        writes,
        codes,
        np.zeros(0, np.int64),
    )
    ticks = np.round(run.window[:, 0] * p.clock_hz).astype(np.int64)
    gi = np.searchsorted(ev.gates[:, 0], ticks, side="right") - 1
    assert ticks.size > 1000 and np.all(gi >= 0)
    for t, row, g in zip(ticks, run.window, ev.gates[gi]):
        _, ah, al, bh, bl = g
        v = leg_volts(ah, al, row[2], p.bus_v) - leg_volts(bh, bl, -row[2], p.bus_v)
        assert v == row[1], (t, v, row[1])
    # the up ramp's compare: the active value at each period's start
    starts = ticks - ticks % p.period_ticks
    li = np.searchsorted(ev.loads[:, 0], starts, side="right") - 1
    cu = ev.loads[li, 1]
    np.testing.assert_array_equal(p.tbprd - np.round(run.window[:, 4] * p.tbprd), cu)
