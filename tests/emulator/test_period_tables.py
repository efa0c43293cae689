"""Whole periods stepped from the period tables are the arithmetic of deriving their
segments: bit for bit, with a dead band (the diode deciding), unipolar, a sagging bus, a
load at zero and period."""

from __future__ import annotations

import numpy as np
import pytest

from gpcemu.core import build
from gpcemu.core.config import resolve
from gpcemu.core.plan import plan
from gpcemu_emulator.hardware import HwSession
from gpcemu_emulator.hw_segments import segment_marks
from gpcemu_emulator.names import BIPOLAR

HW = [
    "gyro.arw_deg_rth=0.05",
    "gyro.bias_dps=0.00028",
    "gyro.bandwidth_hz=1000.0",
    "gyro.lsb_dps=0.0001",
    "pwm.dead_band_ticks=100",
]
SAG = ["faults.bus_sag_start_s=0.1", "faults.bus_sag_end_s=0.3", "faults.bus_sag_v=40.0"]


def _traces(cfg, tabulate: bool):
    hw, ctrl = build.hardware(cfg), plan(cfg).controller()
    s = HwSession(hw, ctrl)
    s.prm = s.prm._replace(tabulate=tabulate)
    n = build.n_samples(cfg)
    _, sp, _ = build.scenario_signals(cfg)
    h = s.advance(sp, build.carrier_base_dps(cfg, hw, n), build.fault_arrays(cfg, 0, n))
    return h, s.state


@pytest.mark.parametrize(
    "sets, scenario",
    [
        (HW, "square"),
        (HW, "rocking"),
        (HW + ["pwm.modulation='unipolar'"], "square"),
        (HW + ["pwm.load='zero_period'"], "square"),
        (["pwm.dead_band_ticks=37", "motor.disturbance_nm=0.01"], "rocking"),
        (HW + SAG, "step"),
        (SAG, "step"),  # no dead band, but a sagging bus: the segments, not the one map
    ],
)
def test_tables_step_periods_as_deriving_their_segments(sets, scenario):
    cfg = resolve(
        overrides=sets,
        flags={"sim.controller": "fixed", "scenario.name": scenario, "scenario.duration_s": 0.6},
    )
    a, sa = _traces(cfg, True)
    b, sb = _traces(cfg, False)
    for name, x, y in zip(a._fields, a, b):
        assert np.array_equal(x, y), name
    assert np.array_equal(sa.x, sb.x) and np.array_equal(sa.regs, sb.regs)
    assert np.abs(a.code).max() > 100  # the loop did work


def test_tables_hold_every_compare_values_segments():
    cfg = resolve(overrides=HW)
    s = HwSession(build.hardware(cfg), plan(cfg).controller())
    tb, db = s.prm.tbprd, s.prm.dead_band_ticks
    marks = np.zeros(16, np.int64)
    for c in (0, 1, 99, 100, 1250, tb - 100, tb - 1, tb):
        n = segment_marks(0, 2 * tb, c, c, tb, db, BIPOLAR, marks)
        lengths = [int(d) for d in np.diff(marks[:n]) if d > 0]
        assert list(s.tabs.seg_m[c, : s.tabs.seg_n[c]]) == lengths
        assert sum(lengths) == 2 * tb
    assert s.tabs.vtab.size == 0  # no one-map table with a dead band
