"""The DSP28335 timing budget: operation counts from the generated C, times a cost model.

The counts come from the code itself: the generated C built with ``-DGPC_COUNT_OPS``
counts every primitive it executes (``gpcemu.handoff.codegen.OPS``); the step has no
data-dependent loop, so the count per call is the same for every input (checked), and
equal to :func:`gpcemu.core.design.dsp_cost.step_op_counts` of its shape (the test suite
checks it). The cost model itself is in :mod:`gpcemu.core.design.dsp_cost`.
"""

from __future__ import annotations

import numpy as np

from gpcemu.core.design.dsp_cost import (  # noqa: F401  (re-exported)
    BUDGET_CYCLES,
    LIBRARY_MULTIPLY_CYCLES,
    SYSCLK_HZ,
    Cost,
    CostModel,
)
from gpcemu.core.design.fpu_cost import FpuCostModel
from gpcemu.core.design.quantize import Quantized
from gpcemu.core.design.quantize_qp import QuantizedQp
from gpcemu.handoff import cbuild
from gpcemu.handoff.arithmetic import CDesign


def count_ops(
    qz: Quantized, meas: np.ndarray, ref: np.ndarray, qq: QuantizedQp | None = None
) -> dict[str, float]:
    """Operation counts per call of the instrumented generated C (constrained: ``qq``)
    over the inputs; raises if any call's counts differ from the first's (no
    data-dependent path)."""
    cs = cbuild.build(CDesign.fixed(qz, qq), extra=("-DGPC_COUNT_OPS",))
    return per_call_counts(cs, meas, ref)


def per_call_counts(cs: cbuild.CStep, meas: np.ndarray, ref: np.ndarray) -> dict[str, float]:
    """The counts of one call of the instrumented step ``cs`` over the input words (up to
    200 calls); raises if any call's counts differ from the first's."""
    cst = cs.new_state()
    per_call = None
    for i in range(min(meas.size, 200)):
        cs.run(cst, meas[i : i + 1], ref[i : i + 1])
        c = cs.counts(reset=True)
        if per_call is None:
            per_call = c
        elif c != per_call:
            raise cbuild.BuildError(f"operation counts vary between calls: {per_call} vs {c}")
    if per_call is None:
        raise cbuild.BuildError("no inputs to count the operations of")
    return {k: float(v) for k, v in per_call.items()}


def budget_row(counts: dict[str, float], model) -> dict:
    """Cycles, microseconds and share of the 1 ms budget of one ISR running a step whose
    operation counts are ``counts``, on the cost ``model``."""
    step = model.step_cycles(counts)
    total = step + model.isr_cycles()
    return {
        "counts": counts,
        "step_cycles": step,
        "isr_overhead_cycles": model.isr_cycles(),
        "cycles": total,
        "us_at_150MHz": total / SYSCLK_HZ * 1e6,
        "budget_pct": 100.0 * total / BUDGET_CYCLES,
        "write_latency_us": model.write_cycles(step) / SYSCLK_HZ * 1e6,
    }


def budget(
    qz: Quantized,
    meas: np.ndarray,
    ref: np.ndarray,
    model: CostModel | None = None,
    qq: QuantizedQp | None = None,
) -> dict:
    """Cycles, microseconds and share of the 1 ms budget of one ISR running the step."""
    model = model or CostModel()
    return budget_row(count_ops(qz, meas, ref, qq), model)


def budget_f32(
    prm32: np.ndarray,
    meas32: np.ndarray,
    ref32: np.ndarray,
    model=None,
    qp32: np.ndarray | None = None,
) -> dict:
    """:func:`budget` for the single-precision step (constrained: its problem's ``qp32``)
    on the C28x FPU: the counts of its C built as the C28x builds it (``-DGPC_FPU_FTZ``),
    the cost model of :mod:`gpcemu.core.design.fpu_cost`."""
    model = model or FpuCostModel()
    cs = cbuild.build(CDesign.single(prm32, qp32), extra=("-DGPC_COUNT_OPS", "-DGPC_FPU_FTZ"))
    meas_w = np.ascontiguousarray(meas32, np.float32).view(np.int32)
    ref_w = np.ascontiguousarray(ref32, np.float32).view(np.int32)
    return budget_row(per_call_counts(cs, meas_w, ref_w), model)
