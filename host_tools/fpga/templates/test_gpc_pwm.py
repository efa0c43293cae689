"""cocotb test: the generated PWM block against the gpcemu emulator's block model.

Run by run_cosim.py (``make test``). The stimulus comes from cosim.json (seeded); every
change of the gate drives and of the loaded compare value is recorded with its tick and
compared with gpcemu_emulator.pwm_block; the counts go to the file GPC_PWM_RESULT names.
"""

import json
import os

import cocotb
import numpy as np
from cocotb.triggers import Timer
from cocotb.utils import get_sim_time

from gpcemu.fpga.cosim import TICK_NS, compare, expected, gate_word, stimulus


async def watch(signal, out):
    """Record ``(tick, value)`` at every change of ``signal``: the value it settles to in
    that tick (a bus of several registers passes through intermediate values in the
    delta cycles of one edge); unresolved values before the first edge are skipped."""
    while True:
        await signal.value_change
        if not signal.value.is_resolvable:
            continue
        tick = (int(get_sim_time("ns")) - TICK_NS // 2) // TICK_NS
        value = int(signal.value)
        if out and out[-1][0] == tick:
            out.pop()
        if not out or out[-1][1] != value:
            out.append((tick, value))


@cocotb.test()
async def pwm_block_matches_the_emulator(dut):
    with open(os.environ["GPC_PWM_COSIM"]) as fh:
        cfg = json.load(fh)
    stim = stimulus(cfg)
    gates, loads = [], []
    cocotb.start_soon(watch(dut.gates, gates))
    cocotb.start_soon(watch(dut.cmp_active, loads))
    writes = dict(zip(stim["write_ticks"].tolist(), stim["write_codes"].tolist()))
    resets = set(stim["reset_ticks"].tolist()) | {0}
    events = sorted(set(writes) | resets)
    now = 0  # ns; inputs change between edges, 5 ns before the edge of their tick
    driving = False
    for t in events:
        if driving and 10 * t > now:  # clear the last event's inputs after its edge
            await Timer(10, unit="ns")
            now += 10
            dut.rst.value = 0
            dut.wr.value = 0
            driving = False
        if 10 * t > now:
            await Timer(10 * t - now, unit="ns")
            now = 10 * t
        dut.rst.value = 1 if t in resets else 0
        dut.wr.value = 1 if t in writes else 0
        dut.code.value = writes.get(t, 0)
        driving = True
    await Timer(10, unit="ns")
    now += 10
    dut.rst.value = 0
    dut.wr.value = 0
    await Timer(10 * int(stim["n_ticks"]) - now, unit="ns")
    model = expected(cfg, stim)
    bad_g, first_g = compare(gate_word(model.gates), np.array(gates, dtype=np.int64))
    bad_l, first_l = compare(model.loads, np.array(loads, dtype=np.int64))
    result = {
        "periods": cfg["periods"],
        "ticks": int(stim["n_ticks"]),
        "writes": len(writes),
        "resets": len(resets) - 1,
        "gate_edges": len(gates),
        "compare_loads": len(loads),
        "mismatches": bad_g + bad_l,
        "first_mismatch_tick": first_g if first_g is not None else first_l,
    }
    with open(os.environ["GPC_PWM_RESULT"], "w") as fh:
        json.dump(result, fh, indent=1)
    assert result["mismatches"] == 0, result
