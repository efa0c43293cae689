"""The emulator's waveforms as VCD (``gpcemu simulate --vcd FILE``), with pyvcd.

Over a window of the run, on the FPGA clock's timescale (one VCD step is one tick):
the PWM block as the HDL computes it (the counter, the active and shadow compare values,
the four switch drives, from :func:`gpcemu_emulator.pwm_block.run_block` fed the run's own code
writes), the power stage and the plant as the emulated loop advanced them (bridge
voltage, armature current, motor rate at every segment start of the carrier window), and
the DSP (the ISR's sample instant, the write strobe, the code). Open it in GTKWave beside
the RTL's ``rtl.vcd`` from the FPGA bundle.
"""

from __future__ import annotations

import math
import os

import numpy as np
from vcd import VCDWriter

from gpcemu.output.folders import output_file
from gpcemu_emulator.hardware import Hardware
from gpcemu_emulator.names import LOAD_MODES, MODULATIONS
from gpcemu_emulator.pwm_block import run_block


def _timescale(clock_hz: float) -> tuple[int, str]:
    """The VCD timescale of one clock tick (pyvcd takes 1, 10 or 100 of a unit)."""
    tick_s = 1.0 / clock_hz
    for unit, scale in (
        ("s", 1.0),
        ("ms", 1e-3),
        ("us", 1e-6),
        ("ns", 1e-9),
        ("ps", 1e-12),
        ("fs", 1e-15),
    ):
        for mag in (100, 10, 1):
            if math.isclose(tick_s, mag * scale, rel_tol=1e-9):
                return mag, unit
    raise ValueError(f"a clock tick of {tick_s:g} s is not 1, 10 or 100 of a time unit")


def write_vcd(
    path: str, hw: Hardware, code: np.ndarray, window_rows: np.ndarray, tick0: int, tick1: int
) -> dict:
    """Write the window ``[tick0, tick1)`` of a run to ``path``; returns a summary.

    ``code`` is the run's code per control period, ``window_rows`` its carrier window
    (rows of :data:`gpcemu_emulator.hw_loop.WINDOW_COLUMNS`) covering the same span."""
    events = _events(hw, code, window_rows, tick0, tick1)
    mag, unit = _timescale(hw.pwm.clock_hz)
    _write_events(path, events, max(2, (2 * hw.pwm.tbprd).bit_length()), mag, unit)
    return {
        "file": path,
        "from_tick": tick0,
        "to_tick": tick1,
        "timescale": f"{mag} {unit}",
        "changes": len(events),
        "bytes": os.path.getsize(path),
    }


def _events(
    hw: Hardware, code: np.ndarray, window_rows: np.ndarray, tick0: int, tick1: int
) -> list[tuple[int, int, str, float]]:
    """Every change in ``[tick0, tick1]`` as ``(tick, order, name, value)``, in order: the
    PWM block's (replayed from the codes), the DSP's ISR and writes, the plant's rows."""
    p = hw.pwm
    lp = hw.loop_params()
    ctrl_ticks = p.periods_per_control * p.period_ticks
    n = code.size
    isr_ticks = np.arange(n) * ctrl_ticks + lp.sample_ticks
    write_ticks = isr_ticks + lp.latency_ticks
    codes = code.astype(np.int64)
    ev = run_block(
        p,
        hw.dead_band_ticks,
        MODULATIONS.index(hw.modulation),
        LOAD_MODES.index(hw.load),
        tick1,
        write_ticks,
        codes,
        np.zeros(0, np.int64),
    )
    events: list[tuple[int, int, str, float]] = []  # (tick, order, name, value)

    def before(rows: np.ndarray) -> np.ndarray:
        """Rows from the last one at or before tick0 to tick1."""
        i = max(0, int(np.searchsorted(rows[:, 0], tick0, side="right")) - 1)
        return rows[i:][rows[i:, 0] < tick1]

    for t, ah, al, bh, bl in before(ev.gates).tolist():
        for name, v in (("a_hi", ah), ("a_lo", al), ("b_hi", bh), ("b_lo", bl)):
            events.append((max(t, tick0), 1, name, v))
    for t, v in before(ev.loads).tolist():
        events.append((max(t, tick0), 1, "cmp_active", v))
    for t, v in before(ev.shadows).tolist():
        events.append((max(t, tick0), 1, "cmp_shadow", v))
    for t in range(tick0, tick1):
        tau = t % p.period_ticks
        events.append((t, 0, "ctr", tau if tau <= p.tbprd else p.period_ticks - tau))
    k_isr = [k for k in range(n) if tick0 <= isr_ticks[k] < tick1]
    events.append((tick0, 2, "isr", 0))
    events.append((tick0, 2, "wr", 0))
    k_last = max((k for k in range(n) if write_ticks[k] <= tick0), default=None)
    events.append((tick0, 2, "code", int(codes[k_last]) if k_last is not None else 0))
    for k in k_isr:
        events += [(int(isr_ticks[k]), 2, "isr", 1), (int(isr_ticks[k]) + 1, 2, "isr", 0)]
    for k in range(n):
        if tick0 <= write_ticks[k] < tick1:
            t = int(write_ticks[k])
            events += [(t, 2, "wr", 1), (t, 2, "code", int(codes[k])), (t + 1, 2, "wr", 0)]
    rows = window_rows[
        (window_rows[:, 0] * p.clock_hz >= tick0 - 0.5)
        & (window_rows[:, 0] * p.clock_hz < tick1 - 0.5)
    ]
    for t_s, volts, amps, rate, _ in rows.tolist():
        t = round(t_s * p.clock_hz)
        events += [(t, 3, "bridge_v", volts), (t, 3, "current_a", amps), (t, 3, "rate_dps", rate)]
    events = [e for e in events if tick0 <= e[0] < tick1 + 1]
    events.sort(key=lambda e: (e[0], e[1]))
    return events


def _write_events(path: str, events: list, cw: int, mag: int, unit: str) -> None:
    """The VCD of ``events`` (counters ``cw`` bits wide), written whole to ``path``."""
    with (
        output_file(path, "--vcd") as tmp,
        open(tmp, "w") as fh,
        VCDWriter(fh, timescale=(mag, unit), date="", version="gpcemu simulate --vcd") as w,
    ):
        var = {
            "ctr": w.register_var("pwm", "ctr", "integer", size=cw),
            "cmp_active": w.register_var("pwm", "cmp_active", "integer", size=cw),
            "cmp_shadow": w.register_var("pwm", "cmp_shadow", "integer", size=cw),
            **{
                g: w.register_var("pwm", g, "wire", size=1)
                for g in ("a_hi", "a_lo", "b_hi", "b_lo")
            },
            "bridge_v": w.register_var("bridge", "bridge_v", "real"),
            "current_a": w.register_var("motor", "current_a", "real"),
            "rate_dps": w.register_var("motor", "rate_dps", "real"),
            "isr": w.register_var("dsp", "isr", "wire", size=1),
            "wr": w.register_var("dsp", "wr", "wire", size=1),
            "code": w.register_var("dsp", "code", "integer", size=16),
        }
        reals = ("bridge_v", "current_a", "rate_dps")
        for t, _, name, v in events:
            if name in reals:
                w.change(var[name], t, float(v))
            else:  # the code as its 16-bit two's complement word
                w.change(var[name], t, int(v) & 0xFFFF if name == "code" else int(v))
