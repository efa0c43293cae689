"""The DSP28335's cost of one GPC step: operation counts per shape times a cost model.

The step has no data-dependent path, so its operation counts are a function of its
shape alone (horizon ``p``, ``na1`` measured outputs, ``nb`` past increments):
:func:`step_op_counts` states them, line by line of the generated C
(``host_tools/handoff/templates/gpc_ctrl.c``), and the test suite checks them against
the C built with ``-DGPC_COUNT_OPS`` (``gpcemu.handoff.cycles``). The cost of each
class is a C28x figure with its source (``docs/target-facts.md``); where TI's documents
give no figure, the cost is derived from the ones they give, and says so. This module is
the simulation's source for ``dsp.latency_source = "cost_model"``: no compiler runs.

>>> step_op_counts(6, 3, 1)["mac"]
36.0
>>> round(write_latency_s(6, 3, 1) * 1e6, 2)
4.89
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar

OPS = ("mac", "mul", "shift", "clamp", "add", "load", "store", "branch")
"""Operation classes counted by the instrumented build."""

LIBRARY_MULTIPLY_CYCLES = 3 * 7 + 2 * 2 + 8 + 8
"""A 64x64->64 multiply as a run-time library call on the C28x (derived, see
:meth:`CostModel.with_library_multiply`)."""
SYSCLK_HZ = 150e6
BUDGET_CYCLES = 150_000  # one 1 ms period at 150 MHz


@dataclass(frozen=True)
class Cost:
    cycles: float
    source: str


@dataclass(frozen=True)
class CostModel:
    """Cycles per operation class on the C28x (0-wait RAM)."""

    ops: dict = field(
        default_factory=lambda: {
            "mac": Cost(
                7,
                "IQmath: Y = _IQmpy(M,X) + B inline is 7 cycles (IMPYL + QMPYL + "
                "LSL64 and the operand loads and add); one 32x32->64 product and add",
            ),
            "mul": Cost(7, "the same figure: the product alone is not cheaper on the sheet"),
            "shift": Cost(
                4,
                "rounding 64-bit shift: _IQNrmpy (16-17 cycles) minus _IQNmpy (13) "
                "is 3-4 cycles for the rounding add and shift; 4 taken",
            ),
            "clamp": Cost(
                4,
                "saturation: _IQNrsmpy (20-21) minus _IQNrmpy (16-17) is 4 cycles "
                "(_IQsat's compare and clamp)",
            ),
            "add": Cost(
                2,
                "64-bit add/subtract: two single-cycle 32-bit instructions "
                "(ADDUL + ADDCL; C28x ALU instructions are single-cycle, SPRU430)",
            ),
            "load": Cost(1, "MOVL from 0-wait RAM, single-cycle (SPRU430)"),
            "store": Cost(1, "MOVL to 0-wait RAM, single-cycle (SPRU430)"),
            "branch": Cost(
                4,
                "assumed: a taken branch refills the 8-stage pipeline's fetch "
                "stages (SPRU430 ch. 4); 4 cycles per loop iteration or test",
            ),
        }
    )
    isr: dict = field(
        default_factory=lambda: {
            "entry": Cost(
                8,
                "interrupt latency to the first ISR instruction, with the automatic "
                "save of 14 words (SPRU430)",
            ),
            "context_save": Cost(16, "full context save: 8 PUSHes (SPRU430)"),
            "context_restore": Cost(16, "restore and IRET (SPRU430)"),
            "call": Cost(8, "assumed: LCR and LRETR around gpc_step, 4 cycles each (a branch)"),
        }
    )

    def with_library_multiply(self) -> CostModel:
        """The same model with every 32x32->64 product a call of the compiler's run-time
        library 64-bit multiply instead of the inline IQmath-style sequence."""
        lib = LIBRARY_MULTIPLY_CYCLES
        src = (
            "derived (no TI figure for the run-time library's 64-bit multiply in the "
            "sources held): three 32x32 partial products at the inline figure (7 each), "
            "two 64-bit adds (2 each), the call and return (8, as 'call'), the four "
            "argument words to the stack and back (8)"
        )
        ops = dict(self.ops)
        ops["mul"] = Cost(lib, src)
        ops["mac"] = Cost(lib + self.ops["add"].cycles, src + "; then the 64-bit add")
        return CostModel(ops=ops, isr=dict(self.isr))

    def step_cycles(self, counts: dict[str, float]) -> float:
        return sum(counts[k] * c.cycles for k, c in self.ops.items())

    def isr_cycles(self) -> float:
        return sum(c.cycles for c in self.isr.values())

    WRITE_PATH: ClassVar[tuple[str, ...]] = ("entry", "context_save", "call")
    """The ISR's costs paid before the step writes its code."""

    def write_cycles(self, step_cycles: float) -> float:
        """Cycles from the ISR's start to the code's write: :data:`WRITE_PATH` (interrupt
        entry, context save, the call) and the step."""
        return step_cycles + sum(self.isr[k].cycles for k in self.WRITE_PATH)


def step_op_counts(p: int, na1: int, nb: int) -> dict[str, float]:
    """Operations of one ``gpc_step`` call of shape ``(p, na1, nb)``, by class.

    Per row ``j`` of the horizon: ``na1 + nb`` multiply-adds of the free response, the
    softened reference's product and multiply-add, the row error's add, shift and
    saturation, the gain's multiply-add. Around the rows: the input clamps, the
    correction's adds, the increment's shifts, clamps and adds, the history shifts and
    the prediction."""
    hist = max(nb - 1, 0)
    counts = {
        "mac": p * (na1 + nb + 2),
        "mul": p + 3,
        "shift": 4 * p + 5,
        "clamp": p + 10,
        "add": 2 * p + 7,
        "load": (na1 - 1) + 1 + hist,
        "store": na1 + 5 + nb,
        "branch": (na1 - 1) + p * (na1 + nb + 2) + 1 + hist,
    }
    return {k: float(counts[k]) for k in OPS}


def write_latency_s(p: int, na1: int, nb: int, model: CostModel | None = None) -> float:
    """Time from the ISR's start to the code's write at 150 MHz: interrupt entry, context
    save, the call and the step of shape ``(p, na1, nb)``."""
    model = model or CostModel()
    return model.write_cycles(model.step_cycles(step_op_counts(p, na1, nb))) / SYSCLK_HZ
