"""``gpcemu bench``'s figures of the firmware steps, for each arithmetic (the Q-format
int32 words, the C28x FPU's float32): the host time per step, the Numba step against the
generated C side by side (:func:`host_step_rows`), and the C28x cycles per ISR, the
generated C's operation counts times the arithmetic's cost model (the integer unit's,
:class:`gpcemu.core.design.dsp_cost.CostModel`, beside its library-multiply case; the
FPU's, :class:`gpcemu.core.design.fpu_cost.FpuCostModel`, built as the C28x builds it:
``-DGPC_FPU_FTZ``).

The host time: the step compiled for its shape and inlined in its loop, the generic step
(shape read at run time) and the generated C (-O2 and the arithmetic's flags), on the
same closed-loop inputs, alternating; min and median of the repeats; every variant's
codes checked equal (:func:`gpcemu.experiments.timing.host_step_times`).
"""

from __future__ import annotations

import numpy as np

from gpcemu.core.config import resolve
from gpcemu.core.design.dsp_cost import step_op_counts
from gpcemu.core.design.fpu_cost import FpuCostModel
from gpcemu.core.plan import plan, plan_fixed
from gpcemu.experiments.timing import host_step_times, square_wave_inputs
from gpcemu.handoff.arithmetic import CDesign
from gpcemu.handoff.cycles import BUDGET_CYCLES, SYSCLK_HZ, CostModel, budget, budget_f32
from gpcemu_firmware import layout as L
from gpcemu_firmware import qp_layout as Q

PRESETS = ("conventional", "eps1.7", "proposed")
"""The presets every arithmetic's step is timed and costed for (at p = 6)."""
HORIZONS = (1, 2, 4, 6, 8, 12, 16)
"""The Q-format step's horizons costed (the proposed design)."""
HORIZONS_F32 = (1, 6, 16)
"""The single-precision step's horizons costed (the proposed design)."""
QP_SETS = ["controller.constraints=qp", "controller.envelope=step"]
"""The constrained controller the benchmarks time: the proposed design with its envelope."""
QP_ITERATIONS = (4, 8, 20)
"""Iteration counts the constrained step is also costed with at p = 6, beside its own."""
QP_N_FIXED = 12
"""The iteration count the constrained step is costed with at p = 1 and p = 16."""
QP_HOST_STEPS = 20_000
"""At most this many steps of the constrained step's host time (a call costs microseconds)."""


def bench_inputs(qz, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Closed-loop inputs (the square wave on the ideal plant) as the Q-format words of
    the quantisation ``qz``, tiled to ``n`` steps."""
    meas, ref = square_wave_inputs("fixed", n)
    return np.ascontiguousarray(qz.rate_to_q(meas)), np.ascontiguousarray(qz.rate_to_q(ref))


def inputs_f32(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Closed-loop float32 inputs (the square wave on the ideal plant under the float32
    firmware), tiled to ``n`` steps."""
    meas, ref = square_wave_inputs("float32", n)
    return meas.astype(np.float32), ref.astype(np.float32)


def host_step_rows(arithmetic: str, steps: int, repeats: int) -> list[dict]:
    """Host time per step of ``arithmetic``'s step (``"fixed"`` or ``"float32"``): each
    preset's at p = 6 on ``steps`` steps, then the constrained step's (``proposed-qp``)."""
    shared = inputs_f32(steps) if arithmetic == "float32" else None
    rows = []
    for preset, sets, n in [(p, ["controller.p=6"], steps) for p in PRESETS] + [
        ("proposed", [*QP_SETS, "controller.p=6"], min(steps, QP_HOST_STEPS))
    ]:
        if shared is None:
            qz, qq = plan_fixed(resolve(preset, overrides=sets)).q_format()
            d, (meas, ref) = CDesign.fixed(qz, qq), bench_inputs(qz, n)
        else:
            c = plan(resolve(preset, overrides=[*sets, "sim.controller=float32"])).controller()
            d, (meas, ref) = CDesign.single(c.prm, c.qp), (shared[0][:n], shared[1][:n])
        name = preset if d.qp is None else "proposed-qp"
        rows.append({"preset": name, **host_step_times(d, meas, ref, repeats)})
    return rows


def _with_library_multiply(row: dict, lib: CostModel) -> dict:
    """A budget row with the library-multiply case beside it: the C28x budget as a range."""
    step = lib.step_cycles(row["counts"])
    total = step + lib.isr_cycles()
    return {
        **row,
        "cycles_library_multiply": total,
        "us_library_multiply": total / SYSCLK_HZ * 1e6,
        "budget_pct_library_multiply": 100.0 * total / BUDGET_CYCLES,
    }


def q_format_cycles(model: CostModel, lib: CostModel) -> list[dict]:
    """The Q-format step's C28x cycle budgets: the presets at p = 6, the proposed design
    at every horizon, the constrained step (at p = 6 with the N its quantiser chooses, at
    p = 1 and 16 with N = :data:`QP_N_FIXED`, as p = 16 is refused a certified N up to
    N_MAX, and at p = 6 what N costs)."""
    shapes = [(preset, [], 6) for preset in PRESETS]
    shapes += [("proposed", [f"controller.p={p}"], p) for p in HORIZONS if p != 6]
    qp_shapes = [(6, None), (1, QP_N_FIXED), (16, QP_N_FIXED)] + [(6, n) for n in QP_ITERATIONS]
    for p, n_iter in qp_shapes:
        n_set = [f"controller.qp_iterations={n_iter}"] if n_iter else []
        shapes.append(("proposed", [*QP_SETS, f"controller.p={p}", *n_set], p))
    cycles = []
    for preset, sets, p in shapes:
        fixed = plan_fixed(resolve(preset, overrides=sets))
        qz, qq = fixed.q_format()
        meas, ref = bench_inputs(qz, 200)
        row = {"preset": preset, "p": p}
        if qq is not None:
            n = fixed.qp_iterations
            row = {"preset": f"proposed-qp N={n}", "p": p, "iterations": n}
        cycles.append(_with_library_multiply({**row, **budget(qz, meas, ref, model, qq)}, lib))
    cycles.sort(key=lambda r: (r["preset"] != "proposed", r["preset"], r["p"]))
    return cycles


def single_cycles(fpu: FpuCostModel, fixed: CostModel) -> list[dict]:
    """The single-precision step's C28x FPU cycles per ISR, beside the Q-format step's of
    the same shape: the presets at p = 6, the proposed design at :data:`HORIZONS_F32`, the
    constrained step at p = 6 with the N its plan chooses."""
    meas, ref = inputs_f32(200)
    rows = []
    shapes = [(name, 6) for name in PRESETS] + [("proposed", p) for p in HORIZONS_F32 if p != 6]
    for preset, p in shapes:
        cfg = resolve(preset, overrides=[f"controller.p={p}", "sim.controller=float32"])
        prm32 = plan(cfg).controller().prm
        row = budget_f32(prm32, meas, ref, fpu)
        na1, nb = int(prm32[L.PRM_NA1]), int(prm32[L.PRM_NB])
        q_cycles = fixed.step_cycles(step_op_counts(p, na1, nb)) + fixed.isr_cycles()
        rows.append(_beside(preset, p, row, q_cycles))
    ctrl = plan(resolve("proposed", overrides=[*QP_SETS, "sim.controller=float32"])).controller()
    row = budget_f32(ctrl.prm, meas, ref, fpu, ctrl.qp)
    qz, qq = plan_fixed(resolve("proposed", overrides=QP_SETS)).q_format()
    z = np.zeros(4, np.int32)
    q_cycles = budget(qz, z, z, fixed, qq)["cycles"]
    rows.append(_beside(f"proposed-qp N={int(ctrl.qp[Q.QP_N])}", 6, row, q_cycles))
    return rows


def _beside(preset: str, p: int, row: dict, q_cycles: float) -> dict:
    return {
        "preset": preset,
        "p": p,
        **row,
        "fixed_cycles": q_cycles,
        "float32_over_fixed": row["cycles"] / q_cycles,
    }
