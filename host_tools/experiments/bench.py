"""Benchmarks: they measure and report; they assert nothing.

The emulated loop's real-time factor is simulated time over the wall time of the
compiled loop alone (PWM, motor, gyro, firmware step; set-up and metrics excluded),
the best of several runs, measured after a warm-up call so that compilation is not
counted.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import numpy as np

from gpcemu.core import build
from gpcemu.core.config import Config, resolve
from gpcemu.core.design.fpu_cost import FpuCostModel
from gpcemu.core.plan import plan, plan_fixed
from gpcemu.experiments.bench_campaign import markdown as campaign_markdown
from gpcemu.experiments.bench_campaign import sweep_throughput
from gpcemu.experiments.bench_loop import markdown as loop_markdown
from gpcemu.experiments.bench_loop import setup_per_run, startup, yardstick
from gpcemu.experiments.bench_steps import (
    host_step_rows,
    q_format_cycles,
    single_cycles,
)
from gpcemu.experiments.paper_cases import HARDWARE
from gpcemu.experiments.timing import HOST_TABLE, host_rows
from gpcemu.handoff.bundle import write_bundle
from gpcemu.handoff.cycles import CostModel, count_ops
from gpcemu.targets.avr_sim import avr_cycle_check, run_avr
from gpcemu.targets.common import AVR_TOOLS, missing
from gpcemu.targets.run import BUNDLES
from gpcemu_emulator.hardware import run as run_hw


def loop_realtime_factor(cfg: Config, repeats: int = 5) -> dict:
    """Real-time factor of the emulated loop of ``cfg`` (best of ``repeats``)."""
    hw = plan(cfg).hardware
    _, sp, _ = build.scenario_signals(cfg)
    base = build.carrier_base_dps(cfg, hw, sp.size)
    best = float("inf")
    for i in range(repeats + 1):
        ctrl = plan(cfg).controller()
        t0 = time.perf_counter()
        run_hw(hw, ctrl, sp, base)
        dt = time.perf_counter() - t0
        if i > 0:  # the first call is the warm-up
            best = min(best, dt)
    sim_s = sp.size * cfg.sim.ts_s
    return {
        "controller": cfg.sim.controller,
        "scenario": cfg.scenario.name,
        "simulated_s": sim_s,
        "wall_s": best,
        "realtime_factor": sim_s / best,
        "ns_per_control_period": best / sp.size * 1e9,
    }


def bench_loops(seconds: float = 20.0, repeats: int = 5) -> list[dict]:
    """The real-time factor for both controllers on square and rocking."""
    out = []
    for ctrl in ("fixed", "float"):
        for scenario in ("square", "rocking"):
            cfg = resolve(
                "proposed",
                flags={
                    "sim.controller": ctrl,
                    "scenario.name": scenario,
                    "scenario.duration_s": seconds,
                },
            )
            out.append(loop_realtime_factor(cfg, repeats))
    return out


AVR_QP_VECTORS = 300
"""Vectors of the constrained bundle the AVR benchmark runs: a call takes about 1 M
cycles, the same for every input (no data-dependent path)."""


def avr_cycles(first: int | None = None) -> dict:
    """The cycle method checked where cycles can be measured: each bundle of ``make
    targets`` but the single-precision ones on the ATmega2560 in simavr, predicted
    (counts x AVR cost model) against measured, on each bundle's ``first`` vectors (None:
    every vector; the constrained step's first :data:`AVR_QP_VECTORS` at most); skipped,
    with the reason, when the AVR tools are absent."""
    gaps = missing(AVR_TOOLS)
    if gaps:
        return {"skipped": f"AVR tools not installed ({', '.join(gaps)}): make setup-tools"}
    rows = []
    model = None
    with tempfile.TemporaryDirectory(prefix="gpcemu-bench-avr-") as tmp:
        for name, (preset, sets) in BUNDLES.items():
            cfg = resolve(preset, overrides=sets)
            if cfg.sim.controller == "float32":
                continue  # no FPU on the AVR: the single-precision bundles run on the M4F
            d = Path(tmp) / name
            write_bundle(cfg, str(d))
            qp = cfg.controller.constraints == "qp"
            # the constrained step's first vectors (all of them take simavr minutes)
            n = min(first or AVR_QP_VECTORS, AVR_QP_VECTORS) if qp else first
            run = run_avr(d, Path(tmp) / f"{name}-run", first=n)
            z = np.zeros(4, np.int32)
            qz, qq = plan_fixed(cfg).q_format()
            chk = avr_cycle_check(d, count_ops(qz, z, z, qq), run["cycles"])
            rows.append(
                {
                    "bundle": name,
                    "p": cfg.controller.p,
                    "vectors": run["vectors"],
                    "expected": run["expected"],  # what the kit's tables hold
                    "passed": run["passed"] and run["table_ok"],
                    "mismatches": run["mismatches"],
                    **{k: v for k, v in chk.items() if k != "cost_model"},
                }
            )
            model = chk["cost_model"]
    return {"rows": rows, "cost_model": model}


def bench_all(
    seconds: float = 20.0,
    repeats: int = 5,
    steps: int = 200_000,
    on_targets: bool = True,
    campaign_runs: int = 400,
    avr_vectors: int | None = None,
) -> dict:
    """Every benchmark of ``gpcemu bench``: host times, cycle budgets (the C28x as a range,
    the method checked on the AVR when ``on_targets``), real-time factors."""
    model = CostModel()
    lib = model.with_library_multiply()
    fpu = FpuCostModel()
    return {
        "host_step": host_step_rows("fixed", steps, repeats),
        "dsp_cycles": q_format_cycles(model, lib),
        "cost_model": {
            k: {"cycles": c.cycles, "source": c.source}
            for k, c in {**model.ops, **model.isr}.items()
        },
        "cost_model_library_multiply": {
            k: {"cycles": lib.ops[k].cycles, "source": lib.ops[k].source} for k in ("mac", "mul")
        },
        "float32": {
            "cycles": single_cycles(fpu, model),
            "host_step": host_step_rows("float32", steps, repeats),
            "cost_model": {
                k: {"cycles": c.cycles, "source": c.source}
                for k, c in {**fpu.ops, **fpu.isr}.items()
            },
        },
        "avr_cycles": avr_cycles(avr_vectors) if on_targets else {"skipped": "not asked for"},
        "emulated_loop": bench_loops(seconds, repeats),
        "loop_yardstick": [
            *(yardstick([], seconds, repeats, a) for a in ("fixed", "float32", "float")),
            yardstick(HARDWARE, max(seconds / 4, 0.05), repeats),
        ],
        "startup": startup(max(2, min(repeats, 5))),
        "setup_per_run": setup_per_run(),
        "campaign": (
            sweep_throughput(campaign_runs, max(2, min(repeats, 3)))
            if campaign_runs
            else {"skipped": "not asked for"}
        ),
    }


def markdown(res: dict) -> str:
    """The benchmark results as Markdown tables."""
    out = [
        "# gpcemu bench",
        "",
        "## Host time per step (same inputs, side by side)",
        "",
        "Min / median of the repeats, ns per step. Numba shaped: the step compiled for its"
        " shape, inlined in its loop; generic: the shape read at run time, called.",
        "",
        *HOST_TABLE,
        *host_rows(res["host_step"]),
        *_dsp_markdown(res),
        *_single_markdown(res["float32"]),
        *_avr_markdown(res["avr_cycles"]),
        *_loop_rows_markdown(res["emulated_loop"]),
        *loop_markdown(res["loop_yardstick"], res["startup"], res["setup_per_run"]),
    ]
    if "runs" in res["campaign"]:
        out += campaign_markdown(res["campaign"])
    return "\n".join(out) + "\n"


def _cost_lines(model: dict, prefix: str = "", cycles: str = "{:g}") -> list[str]:
    """A cost model's entries as list items: each figure and its source."""
    return [
        f"- {prefix}{k}: {cycles.format(v['cycles'])} cycles; {v['source']}"
        for k, v in model.items()
    ]


def _dsp_markdown(res: dict) -> list[str]:
    """The DSP28335's cycles per ISR, and its budget as a range."""
    out = [
        "",
        "## DSP28335 cycles per ISR (cost model x counts of the generated C)",
        "",
        "| preset | p | mac | mul | shift | clamp | add | load | store | branch | step cycles "
        "| ISR cycles | us at 150 MHz | % of 1 ms | write latency us |",
        "|" + "---|" * 15,
    ]
    for r in res["dsp_cycles"]:
        c = r["counts"]
        out.append(
            f"| {r['preset']} | {r['p']} | "
            + " | ".join(
                f"{c[k]:.0f}"
                for k in ("mac", "mul", "shift", "clamp", "add", "load", "store", "branch")
            )
            + f" | {r['step_cycles']:.0f} | {r['cycles']:.0f} | {r['us_at_150MHz']:.2f} | "
            f"{r['budget_pct']:.3f} | {r['write_latency_us']:.2f} |"
        )
    out += ["", "Cost model:", "", *_cost_lines(res["cost_model"])]
    out += [
        "",
        "## DSP28335 budget as a range: 64-bit products inline or library calls",
        "",
        "| preset | p | inline cycles | inline us | library-multiply cycles | "
        "library-multiply us | % of 1 ms (inline .. library) |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in res["dsp_cycles"]:
        out.append(
            f"| {r['preset']} | {r['p']} | {r['cycles']:.0f} | {r['us_at_150MHz']:.2f} | "
            f"{r['cycles_library_multiply']:.0f} | {r['us_library_multiply']:.2f} | "
            f"{r['budget_pct']:.2f} .. {r['budget_pct_library_multiply']:.2f} |"
        )
    return [*out, "", *_cost_lines(res["cost_model_library_multiply"], "library ")]


def _single_markdown(res: dict) -> list[str]:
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
    out += ["", "FPU cost model:", "", *_cost_lines(res["cost_model"])]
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


def _avr_markdown(avr: dict) -> list[str]:
    """The cycle method checked on the AVR, or why it was skipped."""
    out = ["", "## The cycle method checked on an AVR (ATmega2560 in simavr, -Os)", ""]
    if "rows" in avr:
        out += [
            "| bundle | p | vectors | mismatches | predicted cycles | measured mean | "
            "measured min / median / max | predicted / measured |",
            "|---|---|---|---|---|---|---|---|",
        ]
        out += [
            f"| {r['bundle']} | {r['p']} | {r['vectors']} of {r['expected']} | "
            f"{r['mismatches']} | "
            f"{r['predicted']:.0f} | {r['measured_mean']:.0f} | {r['measured_min']} / "
            f"{r['measured_median']} / {r['measured_max']} | {r['ratio']:.3f} |"
            for r in avr["rows"]
        ]
        out += ["", *_cost_lines(avr["cost_model"], "avr ", "{:.1f}")]
    else:
        out.append(f"Skipped: {avr['skipped']}.")
    return out


def _loop_rows_markdown(rows: list[dict]) -> list[str]:
    """The emulated loop's real-time factors."""
    out = [
        "",
        "## Emulated loop",
        "",
        "| controller | scenario | simulated s | wall ms | "
        "ns / control period | real-time factor |",
        "|---|---|---|---|---|---|",
    ]
    for r in rows:
        out.append(
            f"| {r['controller']} | {r['scenario']} | {r['simulated_s']:g} | "
            f"{1e3 * r['wall_s']:.2f} | {r['ns_per_control_period']:.0f} | "
            f"{r['realtime_factor']:.0f} |"
        )
    return out
