"""Co-simulation of the generated PWM block against the emulator's block model.

:func:`stimulus` draws code writes at random instants (with the ticks just before, at
and after each counter zero and period over-weighted), random codes across the whole
16-bit range, and resets in mid-period; :func:`expected` runs the same stimulus through
:func:`gpcemu_emulator.pwm_block.run_block`; the cocotb test (``templates/test_gpc_pwm.py``)
drives the RTL in Icarus Verilog with it and :func:`compare` matches every gate edge and
every change of the loaded compare value, tick for tick. :func:`run` builds and runs it
with cocotb's Python runner.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np

from gpcemu_emulator.pwm import PwmSetup, pwm_setup
from gpcemu_emulator.pwm_block import BlockEvents, run_block

TICK_NS = 10
"""The testbench's clock: the rising edge that starts tick k is at 10 k + 5 ns."""


def _setup(cfg: dict) -> PwmSetup:
    """The emulator's PWM block for the bundle's configuration; refuses a bundle whose
    numbers are not the emulator's (an edited header would test nothing)."""
    p = pwm_setup(
        cfg["clock_hz"], cfg["carrier_hz"], cfg["bus_v"], cfg["volts_per_code"], cfg["control_hz"]
    )
    if (p.tbprd, p.map.gain, p.map.shift, p.map.offset) != (
        cfg["tbprd"],
        cfg["gain"],
        cfg["shift"],
        cfg["offset"],
    ):
        raise ValueError("cosim.json: the block's numbers differ from the emulator's")
    return p


def stimulus(cfg: dict) -> dict:
    """Writes (ticks, codes) and resets (ticks) for ``cfg["periods"]`` carrier periods."""
    rng = np.random.default_rng(cfg["seed"])
    tb, n_per = cfg["tbprd"], cfg["periods"]
    per = 2 * tb
    special = np.array([0, 1, per - 1, tb - 1, tb, tb + 1])
    n_w = int(1.5 * n_per)
    base = rng.integers(0, n_per, n_w) * per
    offs = np.where(rng.random(n_w) < 0.5, rng.choice(special, n_w), rng.integers(0, per, n_w))
    ticks = np.unique(base + offs)
    ticks = ticks[(ticks > 0) & (ticks < n_per * per)]
    pool = np.array([-(2**15), 2**15 - 1, 0, 1, -1, 12000, -12000])
    kind = rng.integers(0, 3, ticks.size)
    codes = np.where(
        kind == 0,
        rng.choice(pool, ticks.size),
        np.where(
            kind == 1,
            rng.integers(-(2**15), 2**15, ticks.size),
            rng.integers(-12000, 12001, ticks.size),
        ),
    )
    resets = np.unique(rng.integers(1, n_per * per, max(1, n_per // 1000)))
    return {
        "write_ticks": ticks.astype(np.int64),
        "write_codes": codes.astype(np.int64),
        "reset_ticks": resets.astype(np.int64),
        "n_ticks": np.int64(n_per * per),
    }


def expected(cfg: dict, stim: dict) -> BlockEvents:
    """The emulator's block model on the stimulus."""
    return run_block(
        _setup(cfg),
        cfg["dead_band_ticks"],
        cfg["modulation"],
        cfg["load"],
        int(stim["n_ticks"]),
        stim["write_ticks"],
        stim["write_codes"],
        stim["reset_ticks"],
    )


def gate_word(rows: np.ndarray) -> np.ndarray:
    """Model gate rows ``(tick, a_hi, a_lo, b_hi, b_lo)`` as ``(tick, {a_hi a_lo b_hi b_lo})``."""
    return np.stack(
        [rows[:, 0], rows[:, 1] * 8 + rows[:, 2] * 4 + rows[:, 3] * 2 + rows[:, 4]], axis=1
    )


def compare(model: np.ndarray, rtl: np.ndarray) -> tuple[int, int | None]:
    """``(mismatching rows, first mismatching tick)`` between two event lists."""
    n = min(len(model), len(rtl))
    bad = np.nonzero(np.any(model[:n] != rtl[:n], axis=1))[0]
    count = int(bad.size) + abs(len(model) - len(rtl))
    if bad.size:
        return count, int(min(model[bad[0], 0], rtl[bad[0], 0]))
    return count, (
        int(model[n:][0, 0]) if len(model) > n else int(rtl[n:][0, 0]) if len(rtl) > n else None
    )


def run(folder: str | os.PathLike, dump: bool = False) -> dict:
    """Build the bundle in ``folder`` with Icarus and run its cocotb test; the result
    the test wrote (``cosim_result.json``)."""
    from cocotb_tools.runner import Icarus

    class IcarusVcd(Icarus):
        """cocotb's Icarus runner passes vvp ``-none`` (no waveform) unless asked for FST;
        GTKWave users want the VCD the testbench's ``$dumpfile`` names."""

        def _test_command(self):
            return [
                [("-vcd" if a == "-none" else a) for a in cmd] for cmd in super()._test_command()
            ]

    d = Path(folder).resolve()
    result = d / "cosim_result.json"
    result.unlink(missing_ok=True)
    runner = IcarusVcd() if dump else Icarus()
    build = d / "sim_build"
    runner.build(
        sources=[d / "gpc_pwm.v", d / "tb_gpc_pwm.v"],
        includes=[d],
        hdl_toplevel="tb_gpc_pwm",
        build_dir=build,
        always=True,
        timescale=("1ns", "1ps"),
    )
    try:
        runner.test(
            test_module="test_gpc_pwm",
            hdl_toplevel="tb_gpc_pwm",
            build_dir=build,
            test_dir=d,  # vvp runs here: rtl.vcd lands in the bundle
            plusargs=["+dump"] if dump else [],
            extra_env={"GPC_PWM_COSIM": str(d / "cosim.json"), "GPC_PWM_RESULT": str(result)},
        )
    except (SystemExit, RuntimeError):  # the runner's word for a failed test
        if not result.exists():  # it failed before comparing: a real error
            raise
    return json.loads(result.read_text())
