"""The DSP28335's cost of one single-precision GPC step on its FPU: operation counts per
shape times a cost model, beside :mod:`gpcemu.core.design.dsp_cost` (the Q-format step's).

The counts are those of the generated C (``host_tools/handoff/templates/gpc_ctrl.c`` over
``gpc_arith_f32.h``) as the C28x builds it, with ``GPC_FPU_FTZ`` (the FPU flushes
subnormal results itself, so only the two inputs are flushed in code):
:func:`step_op_counts_f32` states them line
by line and the test suite checks them against that C built with ``-DGPC_COUNT_OPS``.
The cost of each class is a C28x FPU figure with its source: TI's FPU instruction set
guide (SPRUEO2) gives MPYF32, ADDF32, SUBF32 and MACF32 two pipelined cycles with one
delay slot ("2p"), the conversions between integer and float 2p, and loads, stores,
compares, MINF32 and MAXF32 one cycle with none. The model leaves every delay slot
unfilled (each result here feeds the next operation): an upper figure, marked derived.

>>> step_op_counts_f32(6, 3, 2)["fmac"]
42.0
>>> FpuCostModel().step_cycles(step_op_counts_f32(6, 3, 2)) > 0
True
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar

from gpcemu.core.design.dsp_cost import Cost, CostModel

OPS_F32 = ("fmac", "fmpy", "fadd", "fclamp", "fconv", "flush", "load", "store", "branch")
"""Operation classes of the single-precision step (``templates/gpc_arith_f32.h``)."""

SPRUEO2 = "TI SPRUEO2 (C28x FPU instruction set), pipeline chapter"


@dataclass(frozen=True)
class FpuCostModel(CostModel):
    """Cycles per operation class of the single-precision step on the C28x FPU (the
    interrupt's costs are the Q-format model's, and the FPU registers' save and
    restore)."""

    ops: dict = field(
        default_factory=lambda: {
            "fmac": Cost(
                4,
                "derived: the product (MPYF32, 2p) and the dependent sum (ADDF32, 2p), each "
                f"delay slot unfilled ({SPRUEO2}); MACF32 software-pipelined would take less",
            ),
            "fmpy": Cost(2, f"MPYF32: 2p, its delay slot unfilled ({SPRUEO2})"),
            "fadd": Cost(2, f"ADDF32 / SUBF32: 2p, the delay slot unfilled ({SPRUEO2})"),
            "fclamp": Cost(2, f"MAXF32 then MINF32: single-cycle each ({SPRUEO2})"),
            "fconv": Cost(
                6,
                "derived: the C's rounding to nearest (ADDF32 and SUBF32 of 1.5 * 2^23, 2p "
                f"each) and F32TOI32 (2p) ({SPRUEO2}); F32TOI16R alone would be 2",
            ),
            "flush": Cost(
                4,
                "derived: two CMPF32 (single-cycle, " + SPRUEO2 + "), the flags moved to the "
                "CPU (MOVST0, 1) and a conditional MOV32 (1)",
            ),
            "load": Cost(1, f"MOV32 RaH, mem32: single-cycle ({SPRUEO2})"),
            "store": Cost(1, f"MOV32 mem32, RaH: single-cycle ({SPRUEO2})"),
            "branch": CostModel().ops["branch"],
        }
    )
    isr: dict = field(
        default_factory=lambda: {
            **CostModel().isr,
            "fpu_save": Cost(
                10,
                "derived: the ISR saves R0H..R7H, STF and RB, a single-cycle MOV32 or PUSH "
                f"each ({SPRUEO2})",
            ),
            "fpu_restore": Cost(10, "derived: their restore, as their save"),
        }
    )

    WRITE_PATH: ClassVar[tuple[str, ...]] = ("entry", "context_save", "fpu_save", "call")


def step_op_counts_f32(p: int, na1: int, nb: int) -> dict[str, float]:
    """Operations of one single-precision ``gpc_step`` of shape ``(p, na1, nb)`` built
    with ``GPC_FPU_FTZ``, by class.

    Per row ``j``: ``na1 + nb`` multiply-adds of the free response, the softened
    reference's product and multiply-add, the row error's subtraction, the gain's
    multiply-add, two loop tests and one per term. Around the rows: the two input flushes
    and clamps, the prediction error and its integral (a subtraction, an addition, two
    clamps), the increment (a product and a subtraction), the code (an addition, a
    subtraction, two clamps), the prediction (two products, two additions), the code's
    conversion, the history shifts and the stores."""
    hist = max(nb - 1, 0)
    counts = {
        "fmac": p * (na1 + nb + 2),
        "fmpy": p + 3,
        "fadd": p + 7,
        "fclamp": 6,
        "fconv": 1,
        "flush": 2,
        "load": (na1 - 1) + 1 + hist,
        "store": na1 + 5 + nb,
        "branch": (na1 - 1) + p * (na1 + nb + 2) + 1 + hist,
    }
    return {k: float(counts[k]) for k in OPS_F32}
