"""The emulated loop against its yardstick, the start-up of a command, the set-up of a run.

* Yardstick: the project's compiled loop, the lean kernel and the arithmetic floor
  (:mod:`gpcemu.experiments.lean_loop`), timed alternately in one process on the same
  inputs (the loop alone: set-up and metrics excluded), the lean kernel's traces checked
  equal to the project's on every repeat; real-time factors and their ratio as min and
  median of the repeats, with and without the dead band.
* Start-up: a fresh ``gpcemu simulate --duration 1 --json`` process (warm Numba cache),
  and a fresh process that only imports the CLI and the simulate path (which loads the
  kernels compiled at import from the cache): the difference is the rest.
* Set-up: in process, the plan of a run's configuration (:func:`gpcemu.core.plan.plan`:
  the keys, the rules, the design, the quantisation, the hardware) and the build of the
  run before its loop starts (the controller's fresh states, the tables, the session, the
  inputs: :func:`gpcemu.core.simulate.prepare_emulated`), when only a controller
  parameter changed and when the plant changed.
"""

from __future__ import annotations

import statistics
import subprocess
import sys
import time

import numpy as np

from gpcemu.core import build
from gpcemu.core.config import resolve, with_values
from gpcemu.core.plan import plan
from gpcemu.core.simulate import prepare_emulated, simulate
from gpcemu.experiments.lean_loop import firmware_arrays, floor_run, lean_run, supported
from gpcemu_emulator.hardware import HwSession
from gpcemu_emulator.hw_loop import Faults, HwTraces, run_emulated


def _mm(xs: list[float]) -> dict:
    return {"min": min(xs), "median": statistics.median(xs)}


def _best(xs: list[float]) -> dict:  # a rate: the best is the largest
    return {"max": max(xs), "median": statistics.median(xs)}


def yardstick(sets: list[str], seconds: float, repeats: int, arithmetic: str = "fixed") -> dict:
    """Real-time factors of the project's loop, the lean kernel and the floor, under the
    firmware of ``arithmetic`` (``sim.controller``: fixed, float32 or float)."""
    cfg = resolve(
        "proposed",
        overrides=sets,
        flags={
            "sim.controller": arithmetic,
            "sim.plant": "emulated",
            "scenario.name": "square",
            "scenario.duration_s": seconds,
        },
    )
    hw = plan(cfg).hardware
    _, sp, _ = build.scenario_signals(cfg)
    base = build.carrier_base_dps(cfg, hw, sp.size)
    n = sp.size
    rtf: dict[str, list[float]] = {"project": [], "lean": [], "floor": []}
    for i in range(repeats + 1):
        ctrl = plan(cfg).controller()
        s = HwSession(hw, ctrl)
        why = supported(s.prm)
        if why:
            raise ValueError(f"lean kernel: {why}")
        noise = s.sigma * s.rng.standard_normal(n) if s.rng is not None else np.zeros(0)
        out = HwTraces.empty(n)
        lean_ctrl = plan(cfg).controller()
        meas, code = np.zeros(n), np.zeros(n)
        args = (s.prm, s.phi, s.gam, s.tabs)
        t0 = time.perf_counter()
        run_emulated(*args, ctrl, s.state, sp, base, noise, Faults.none(), out, s.win, None)
        t1 = time.perf_counter()
        lean_run(
            *args, *firmware_arrays(lean_ctrl), lean_ctrl.rate_frac, sp, base, noise, meas, code
        )
        t2 = time.perf_counter()
        floor_run(*args, n * s.prm.periods_per_control, s.prm.tbprd // 2)
        t3 = time.perf_counter()
        if not (np.array_equal(meas, out.meas_dps) and np.array_equal(code, out.code)):
            raise RuntimeError("the lean kernel's traces differ from the project loop's")
        if i > 0:  # the first round is the warm-up
            for k, dt in (("project", t1 - t0), ("lean", t2 - t1), ("floor", t3 - t2)):
                rtf[k].append(seconds / dt)
    ratio = [p / q for p, q in zip(rtf["project"], rtf["lean"])]
    return {
        "config": "dead band (configs/hardware.toml)" if sets else "default",
        "arithmetic": arithmetic,
        "simulated_s": seconds,
        "realtime_factor": {k: _best(v) for k, v in rtf.items()},
        "project_over_lean": {
            "of_best": max(rtf["project"]) / max(rtf["lean"]),
            "median": statistics.median(ratio),
        },
        "project_over_floor": max(rtf["project"]) / max(rtf["floor"]),
    }


def startup(repeats: int = 3) -> dict:
    """Wall seconds of fresh processes (warm Numba cache); see the module text."""
    exe = [sys.executable, "-m", "gpcemu.cli", "simulate", "--duration", "1", "--json"]
    imp = [sys.executable, "-c", "import gpcemu.cli, gpcemu.core.simulate"]
    helps = [sys.executable, "-m", "gpcemu.cli", "--help"]
    subprocess.run(exe, capture_output=True, check=True)  # the cache is warm
    whole, imports, helped = [], [], []
    for _ in range(repeats):
        t0 = time.perf_counter()
        subprocess.run(exe, capture_output=True, check=True)
        t1 = time.perf_counter()
        subprocess.run(imp, capture_output=True, check=True)
        t2 = time.perf_counter()
        subprocess.run(helps, capture_output=True, check=True)
        t3 = time.perf_counter()
        whole.append(t1 - t0)
        imports.append(t2 - t1)
        helped.append(t3 - t2)
    return {
        "command": "gpcemu simulate --duration 1 --json",
        "wall_s": _mm(whole),
        "imports_s": _mm(imports),
        "help_s": _mm(helped),
        "rest_s": {"median": max(0.0, statistics.median(whole) - statistics.median(imports))},
    }


def setup_per_run(runs: int = 40) -> dict:
    """In-process set-up of a 1 s run (fixed-point firmware, emulated hardware), seconds:
    a new controller parameter each run, and a new load inertia each run; and the plan of
    each run's configuration before it (``plan(with_values(...))``: the keys, the rules
    between them, the design, the quantisation, the hardware; a new load inertia is a new
    plant, whose tick tables the rules build once to check them)."""
    base = resolve(
        "proposed",
        flags={"sim.controller": "fixed", "sim.plant": "emulated", "scenario.duration_s": 1.0},
    )
    simulate(base)
    out = {}
    for label, key, lo, hi in (
        ("controller_change", "controller.alpha", 0.5, 0.9),
        ("plant_change", "plant.inertia_factor", 0.5, 2.0),
    ):
        plans, checks = [], []
        for v in np.linspace(lo, hi, runs):
            t0 = time.perf_counter()
            plans.append(plan(with_values(base, {key: float(v)})))
            checks.append(time.perf_counter() - t0)
        ts = []
        for p in plans:
            t0 = time.perf_counter()
            _, sp, _ = build.scenario_signals(p.cfg)
            prepare_emulated(p, sp, p.controller())
            ts.append(time.perf_counter() - t0)
        out[label] = {"key": key, **_mm(ts), "plan_s": _mm(checks)}
    return out


def markdown(loops: list[dict], start: dict, setup: dict) -> list[str]:
    """The bench report's sections."""
    out = [
        "",
        "## The emulated loop against its yardstick (loop only, same inputs)",
        "",
        "Real-time factor, best / median of the repeats; the lean kernel's traces equal "
        "the project's on every repeat.",
        "",
        "| configuration | firmware | project loop | lean kernel | project / lean (best, median) "
        "| arithmetic floor | project / floor |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in loops:
        f = r["realtime_factor"]
        out.append(
            f"| {r['config']} | {r['arithmetic']} | "
            f"{f['project']['max']:.0f} / {f['project']['median']:.0f} | "
            f"{f['lean']['max']:.0f} / {f['lean']['median']:.0f} | "
            f"{r['project_over_lean']['of_best']:.3f}, {r['project_over_lean']['median']:.3f} | "
            f"{f['floor']['max']:.0f} | {r['project_over_floor']:.3f} |"
        )
    w, i = start["wall_s"], start["imports_s"]
    c, p = setup["controller_change"], setup["plant_change"]
    out += [
        "",
        "## Start-up and set-up",
        "",
        f"- `{start['command']}`, a fresh process, warm Numba cache: {w['min']:.2f} s "
        f"(min), {w['median']:.2f} s (median); of it the interpreter and the imports "
        f"(numba, numpy, scipy.linalg and the kernels compiled at import, loaded from the "
        f"cache) {i['median']:.2f} s, the rest (the other kernels' loading, the run, the "
        f"output) {start['rest_s']['median']:.2f} s.",
        f"- `gpcemu --help`, a fresh process (it loads no numpy, no Numba): "
        f"{start['help_s']['min']:.3f} s (min), {start['help_s']['median']:.3f} s (median).",
        f"- set-up of a 1 s run in process from its plan (fresh states, tables, session, "
        f"inputs): {1e3 * c['min']:.3f} / {1e3 * c['median']:.3f} ms (min / median) when "
        f"`{c['key']}` changes, {1e3 * p['min']:.3f} / {1e3 * p['median']:.3f} ms when "
        f"`{p['key']}` changes (new tick and period tables).",
        f"- the plan of each run's configuration (keys, rules, design, quantisation, "
        f"hardware): {1e3 * c['plan_s']['min']:.3f} / {1e3 * c['plan_s']['median']:.3f} ms "
        f"when `{c['key']}` changes, {1e3 * p['plan_s']['min']:.3f} / "
        f"{1e3 * p['plan_s']['median']:.3f} ms when `{p['key']}` changes (a new plant: "
        f"its tick tables built once to check that they are exact).",
    ]
    return out
