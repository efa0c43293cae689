"""``gpcemu bench``'s single-precision part: the float32 step's C28x FPU cycles beside the
Q-format step's, and its host time per step, Numba against the generated C, side by side.

* Cycles: operation counts of the generated single-precision C built as the C28x builds
  it (``-DGPC_FPU_FTZ``), times :class:`gpcemu.core.design.fpu_cost.FpuCostModel` (every
  figure with its source); beside each, the Q-format step's cycles of the same shape
  (``gpcemu.core.design.dsp_cost``), and the ratio.
* Host time: the float32 step compiled for its shape and inlined in its loop, the
  generic float32 step (shape read at run time), and the generated C (-O2, the float
  flags), on the same closed-loop inputs, alternating; min and median of the repeats;
  every variant's codes checked equal.
"""

from __future__ import annotations

import numpy as np

from gpcemu.core.config import resolve
from gpcemu.core.design.dsp_cost import CostModel, step_op_counts
from gpcemu.core.design.fpu_cost import FpuCostModel
from gpcemu.core.plan import plan, plan_fixed
from gpcemu.experiments.timing import HOST_TABLE, host_rows, host_step_times, square_wave_inputs
from gpcemu.handoff.arithmetic import CDesign
from gpcemu.handoff.cycles import budget, budget_f32
from gpcemu_firmware import layout as L
from gpcemu_firmware import qp_layout as Q

HORIZONS_F32 = (1, 6, 16)
QP_SETS = ["controller.constraints=qp", "controller.envelope=step"]


def inputs_f32(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Closed-loop float32 inputs (the square wave on the ideal plant under the float32
    firmware), tiled to ``n`` steps."""
    meas, ref = square_wave_inputs("float32", n)
    return meas.astype(np.float32), ref.astype(np.float32)


def bench_f32(steps: int = 200_000, repeats: int = 5) -> dict:
    """The single-precision rows of ``gpcemu bench``."""
    fpu, fixed = FpuCostModel(), CostModel()
    meas, ref = inputs_f32(steps)
    rows, host = [], []
    shapes = [(name, 6) for name in ("conventional", "eps1.7", "proposed")]
    shapes += [("proposed", p) for p in HORIZONS_F32 if p != 6]
    for preset, p in shapes:
        cfg = resolve(preset, overrides=[f"controller.p={p}", "sim.controller=float32"])
        prm32 = plan(cfg).controller().prm
        row = budget_f32(prm32, meas[:200], ref[:200], fpu)
        na1, nb = int(prm32[L.PRM_NA1]), int(prm32[L.PRM_NB])
        q_cycles = fixed.step_cycles(step_op_counts(p, na1, nb)) + fixed.isr_cycles()
        rows.append(
            {
                "preset": preset,
                "p": p,
                **row,
                "fixed_cycles": q_cycles,
                "float32_over_fixed": row["cycles"] / q_cycles,
            }
        )
        if p == 6:
            host.append(
                {"preset": preset, **host_step_times(CDesign.single(prm32), meas, ref, repeats)}
            )
    # the constrained step with the envelope at p = 6, with the N its quantiser chooses
    cfg = resolve("proposed", overrides=[*QP_SETS, "sim.controller=float32"])
    ctrl = plan(cfg).controller()
    row = budget_f32(ctrl.prm, meas[:200], ref[:200], fpu, ctrl.qp)
    qcfg = resolve("proposed", overrides=QP_SETS)
    qz, qq = plan_fixed(qcfg).q_format()
    z = np.zeros(4, np.int32)
    q_cycles = budget(qz, z, z, fixed, qq)["cycles"]
    qp_meas, qp_ref = meas[: min(steps, 20_000)], ref[: min(steps, 20_000)]
    host.append(
        {
            "preset": "proposed-qp",
            **host_step_times(CDesign.single(ctrl.prm, ctrl.qp), qp_meas, qp_ref, repeats),
        }
    )
    rows.append(
        {
            "preset": f"proposed-qp N={int(ctrl.qp[Q.QP_N])}",
            "p": 6,
            **row,
            "fixed_cycles": q_cycles,
            "float32_over_fixed": row["cycles"] / q_cycles,
        }
    )
    return {
        "cycles": rows,
        "host_step": host,
        "cost_model": {
            k: {"cycles": c.cycles, "source": c.source} for k, c in {**fpu.ops, **fpu.isr}.items()
        },
    }


def markdown(res: dict) -> list[str]:
    """The single-precision section of ``bench.md``."""
    out = [
        "",
        "## The single-precision step (float32 on the C28x FPU)",
        "",
        "C28x FPU cycles per ISR (cost model x counts of the generated C built with "
        "GPC_FPU_FTZ), beside the Q-format step's of the same shape:",
        "",
        "| preset | p | fmac | fmpy | fadd | fclamp | fconv | flush | load | store | branch | "
        "step cycles | ISR cycles | % of 1 ms | Q-format ISR cycles | float32 / Q-format |",
        "|" + "---|" * 16,
    ]
    for r in res["cycles"]:
        c = r["counts"]
        out.append(
            f"| {r['preset']} | {r['p']} | "
            + " | ".join(f"{v:.0f}" for v in c.values())
            + f" | {r['step_cycles']:.0f} | {r['cycles']:.0f} | {r['budget_pct']:.3f} | "
            f"{r['fixed_cycles']:.0f} | {r['float32_over_fixed']:.3f} |"
        )
    out += ["", "FPU cost model:", ""]
    out += [f"- {k}: {v['cycles']:g} cycles; {v['source']}" for k, v in res["cost_model"].items()]
    out += [
        "",
        "Host time per step, min / median ns (shaped: compiled for its shape, inlined; "
        "generic: the shape read at run time; the constrained step's shaped one compiled "
        "for its design, parameters as constants, as its C is):",
        "",
        *HOST_TABLE,
        *host_rows(res["host_step"]),
    ]
    return out
