"""The ``gpcemu`` command line.

Every bad input ends in one line on stderr, ``gpcemu: error: ...``, and exit code 2,
before any output file is written. Each command's module is imported when the command
runs (not to dodge an import cycle: so that ``gpcemu simulate`` does not pay for
matplotlib, the C compiler or the paper's experiments it does not use).
"""

from __future__ import annotations

import argparse
import os
import signal
import sys
import threading
import warnings

from emulator.controller import CONTROLLERS
from emulator.scenarios import SCENARIOS
from host_tools import strict_json
from host_tools.config import PLANTS, PRESETS, ConfigError, resolve, with_values
from host_tools.errors import ToolError
from host_tools.outputs import (
    Terminated,
    check_writable,
    forget_signals,
    on_signal,
    output_folder,
)


INTERNAL_ERROR = 70
"""Exit code of an exception that escaped a command (EX_SOFTWARE of sysexits.h)."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # one line, exit 2 (argparse prints usage too)
        raise ConfigError(message)


class UsageError(ConfigError):
    """Bad use of the command line itself (a path, a combination of options)."""


def _parser() -> argparse.ArgumentParser:
    p = _Parser(
        prog="gpcemu",
        description="Emulator of a GPC rate-loop servo firmware "
        "(DSP28335 + FPGA PWM + DC torque motor).",
    )
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)

    def common(sp):
        sp.add_argument("--preset", help=f"controller preset: {', '.join(PRESETS)}")
        sp.add_argument("--config", metavar="FILE.toml", help="TOML configuration file")
        sp.add_argument(
            "--set",
            dest="overrides",
            action="append",
            default=[],
            metavar="KEY=VALUE",
            help="override, e.g. controller.alpha=0.8",
        )
        sp.add_argument("--json", action="store_true", help="one JSON object on stdout")

    def base_flags(sp):
        sp.add_argument("--scenario", help=f"{', '.join(SCENARIOS)} (default step)")
        sp.add_argument("--controller", help=f"{', '.join(CONTROLLERS)} (default float)")
        sp.add_argument("--plant", help=f"{', '.join(PLANTS)} (default emulated)")
        sp.add_argument("--duration", type=float, metavar="S", help="run length in seconds")

    def campaign_flags(sp):
        sp.add_argument("--out", metavar="DIR", required=True, help="the campaign's folder")
        sp.add_argument(
            "--workers",
            type=int,
            default=None,
            metavar="N",
            help="local Dask workers (default one per core; 0: in this process)",
        )
        sp.add_argument(
            "--scheduler", metavar="tcp://HOST:PORT", help="run on this Dask cluster instead"
        )
        sp.add_argument("--batch", type=int, default=None, metavar="N", help="runs per task")
        sp.add_argument("--resume", action="store_true", help="finish an interrupted campaign")
        sp.add_argument(
            "--fresh", action="store_true", help="discard an interrupted campaign's rows"
        )
        sp.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")

    s = sub.add_parser("simulate", help="run one closed-loop experiment")
    common(s)
    base_flags(s)
    s.add_argument("--out", metavar="DIR", help="write traces/NAME.npy and plot.png here")
    s.add_argument(
        "--vcd",
        metavar="FILE",
        help="write the window's waveforms as VCD "
        "(PWM counter, compares, switch drives, bridge, motor, ISR; emulated plant)",
    )
    s.add_argument(
        "--vcd-window",
        metavar="T0:T1",
        default="0.02:0.021",
        help="the VCD's span in seconds (default 0.02:0.021, one control period)",
    )

    w = sub.add_parser("sweep", help="a campaign: runs over axes of config keys, on Dask")
    common(w)
    base_flags(w)
    w.add_argument(
        "--grid",
        action="append",
        default=[],
        metavar="KEY=V1,V2|A:B:N",
        help="a grid axis: a list of values or N values from A to B",
    )
    w.add_argument(
        "--sample",
        action="append",
        default=[],
        metavar="KEY=LO:HI",
        help="a sampled axis (with --samples)",
    )
    w.add_argument("--samples", type=int, default=0, metavar="N", help="sampled points")
    w.add_argument("--sampler", default="lhs", help="lhs (default), random or sobol")
    w.add_argument("--seeds", type=int, default=0, metavar="N", help="gyro-noise seeds per point")
    w.add_argument("--seed", type=int, default=None, help="base seed (default gyro.seed)")
    w.add_argument("--sweep", metavar="FILE.toml", help="a sweep file: [grid], [samples], [seeds]")
    campaign_flags(w)

    u = sub.add_parser(
        "tune", help="search controller parameters (Optuna TPE on Dask) over a robustness set"
    )
    common(u)
    base_flags(u)
    u.add_argument("--objective", default="itse", help="[w*]metric + ... (default itse)")
    u.add_argument("--aggregate", default="worst", help="worst (default) or mean over the set")
    u.add_argument(
        "--robust",
        action="append",
        default=[],
        metavar="KEY=V1,V2",
        help="a condition axis of the robustness set (default plant.inertia_factor=0.5,1,2)",
    )
    u.add_argument("--scenarios", default="step", help="scenarios of the set (default step)")
    u.add_argument("--max-overshoot", type=float, default=2.0, metavar="PCT")
    u.add_argument(
        "--param",
        action="append",
        default=[],
        metavar="KEY=LO:HI[:log]",
        help="a searched key and its range (replaces its default range, or adds it)",
    )
    u.add_argument("--trials", type=int, default=200, metavar="N")
    u.add_argument("--seed", type=int, default=1, help="the sampler's seed")
    campaign_flags(u)

    q = sub.add_parser("quantize", help="the Q-format table of the fixed-point firmware")
    common(q)
    q.add_argument(
        "--check-steps",
        type=int,
        default=0,
        metavar="N",
        help="also run N steps of firmware vs float64 reference from the same "
        "state and report the largest difference against the bound",
    )

    b = sub.add_parser(
        "bench",
        help="benchmarks: host time per step (Numba vs C), DSP "
        "cycle budget, the emulated loop's real-time factor",
    )
    b.add_argument("--seconds", type=float, default=20.0, help="simulated seconds per loop run")
    b.add_argument("--repeats", type=int, default=5, help="runs per figure (best is kept)")
    b.add_argument(
        "--campaign-runs",
        type=int,
        default=400,
        metavar="N",
        help="1 s runs of the sweep-throughput figure (0: skip it)",
    )
    b.add_argument("--out", metavar="DIR", default="out/bench", help="bench.json, bench.md here")
    b.add_argument("--json", action="store_true", help="one JSON object on stdout")

    g = sub.add_parser("codegen", help="C99 for the DSP: sources, test vectors, driver, Makefile")
    common(g)
    g.add_argument("--out", metavar="DIR", required=True, help="the handoff bundle's folder")
    g.add_argument(
        "--prove",
        action="store_true",
        help="also prove with Frama-C EVA that "
        "gpc_step has no run-time error (16-bit and 64-bit machine models)",
    )

    h = sub.add_parser(
        "hdl",
        help="the FPGA PWM block as Verilog: module, parameters, "
        "cocotb co-simulation against the emulator, lint and synthesis",
    )
    common(h)
    h.add_argument("--out", metavar="DIR", required=True, help="the FPGA bundle's folder")
    h.add_argument(
        "--periods",
        type=int,
        default=10_000,
        help="carrier periods the bundle's co-simulation runs (default 10000)",
    )
    h.add_argument("--seed", type=int, default=1, help="seed of the co-simulation stimulus")

    r = sub.add_parser(
        "paper", help="reproduce the paper's experiments: report.md, paper.json, figures"
    )
    r.add_argument("--out", metavar="DIR", default="out/paper", help="output folder")

    v = sub.add_parser("sil", help="software-in-the-loop: the generated C against the firmware")
    v.add_argument("--steps", type=int, default=1_000_000, help="steps in all (>= 1000)")
    v.add_argument("--json", action="store_true", help="one JSON object on stdout")
    return p


def _check_out_dir(path: str | None) -> None:
    """Refuse an ``--out`` that cannot be written before any work is done."""
    if path:
        check_writable(path)


def _fmt(v) -> str:
    if v is None:
        return "-"
    return f"{v:.6g}" if isinstance(v, float) else str(v)


def _vcd_window(text: str) -> tuple[float, float]:
    try:
        t0, t1 = (float(x) for x in text.split(":"))
    except ValueError:
        raise UsageError(f"--vcd-window '{text}' (allowed: T0:T1 in seconds)") from None
    if not 0.0 <= t0 < t1:
        raise UsageError(f"--vcd-window '{text}' (allowed: 0 <= T0 < T1)")
    return t0, t1


def _cmd_simulate(args) -> int:
    from host_tools.build import n_samples

    flags = _base_flags(args)
    cfg = resolve(args.preset, args.config, args.overrides, flags)
    _check_out_dir(args.out)
    vcd_ticks = None
    if args.vcd:
        from host_tools.build import pwm
        from host_tools.config import duration_s

        t0, t1 = _vcd_window(args.vcd_window)
        if cfg.sim.plant != "emulated":
            raise UsageError("--vcd needs the emulated plant (allowed: --plant emulated)")
        if t1 > duration_s(cfg) + 1e-12:
            raise UsageError(
                f"--vcd-window ends at {t1:g} s, after the run's "
                f"{duration_s(cfg):g} s (allowed: within the run)"
            )
        p = pwm(cfg)
        k0 = int(t0 * p.clock_hz) // p.period_ticks
        k1 = -(-round(t1 * p.clock_hz) // p.period_ticks)
        if k1 - k0 > 1000:
            raise UsageError(
                f"--vcd-window spans {k1 - k0} carrier periods (allowed: at most 1000)"
            )
        if os.path.isdir(args.vcd):
            raise UsageError(f"--vcd '{args.vcd}' is a directory (allowed: a file)")
        vcd_ticks = (round(t0 * p.clock_hz), round(t1 * p.clock_hz))
        cfg = resolve(
            args.preset,
            args.config,
            args.overrides,
            {
                **flags,
                "sim.carrier_trace_start_s": k0 * p.period_ticks / p.clock_hz,
                "sim.carrier_trace_periods": k1 - k0,
            },
        )
    from host_tools.simulate import simulate

    if args.out:
        import numpy as np

        from host_tools.experiments.plots import plot_carrier, plot_run
        from host_tools.simulate import IN_MEMORY_MAX_SAMPLES

        with output_folder(args.out) as tmp:
            traces = os.path.join(tmp, "traces")
            long_run = n_samples(cfg) > IN_MEMORY_MAX_SAMPLES
            run = simulate(cfg, trace_dir=traces if long_run else None)
            if not run.streamed:
                os.makedirs(traces)
                for name, v in run.traces().items():
                    np.save(os.path.join(traces, f"{name}.npy"), v)
            plot_run(run, os.path.join(tmp, "plot.png"))
            if run.carrier is not None and run.carrier.size:
                plot_carrier(run, os.path.join(tmp, "carrier.png"))
    else:
        run = simulate(cfg)
    if vcd_ticks is not None and run.carrier is not None:
        from host_tools.build import hardware
        from host_tools.fpga.vcd import write_vcd

        write_vcd(args.vcd, hardware(cfg), run.code, run.carrier, *vcd_ticks)
    if args.json:
        print(strict_json.dumps({"config": cfg.to_dict(), "metrics": run.metrics}))
    else:
        c = cfg.controller
        print(
            f"gpcemu simulate: scenario {cfg.scenario.name}, correction {c.correction}, "
            f"p={c.p}, alpha={c.alpha}, lambda={c.lam:g}, {cfg.sim.controller} controller, "
            f"{cfg.sim.plant} plant, {n_samples(cfg)} steps"
        )
        width = max(len(k) for k in run.metrics)
        for k, v in run.metrics.items():
            print(f"  {k:<{width}}  {_fmt(v)}")
        if args.out:
            extra = " and carrier.png" if run.carrier is not None and run.carrier.size else ""
            print(f"wrote {args.out}/traces/*.npy, plot.png{extra}")
        if args.vcd:
            print(f"wrote {args.vcd} ({args.vcd_window} s)")
    return 0


def _base_flags(args) -> dict:
    return {
        "scenario.name": args.scenario,
        "sim.controller": args.controller,
        "sim.plant": args.plant,
        "scenario.duration_s": args.duration,
    }


def _campaign_checks(args) -> None:
    if args.workers is not None and not 0 <= args.workers <= 1024:
        raise UsageError(f"--workers {args.workers} (allowed: 0 to 1024)")
    if args.workers is not None and args.scheduler:
        raise UsageError("--workers with --scheduler (allowed: one of them)")
    if args.batch is not None and not 1 <= args.batch <= 100_000:
        raise UsageError(f"--batch {args.batch} (allowed: 1 to 100000)")
    if args.resume and args.fresh:
        raise UsageError("--resume with --fresh (allowed: one of them)")
    _check_out_dir(args.out)


def _cmd_sweep(args) -> int:
    from host_tools.campaigns.axes import SweepSpec, grid_axis, read_sweep_file, sampled_axis
    from host_tools.campaigns.sweep import run_sweep

    cfg = resolve(args.preset, args.config, args.overrides, _base_flags(args))
    _campaign_checks(args)
    spec = read_sweep_file(args.sweep) if args.sweep else SweepSpec(base_seed=cfg.gyro.seed)
    spec.grid += [grid_axis(t) for t in args.grid]
    spec.sampled += [sampled_axis(t) for t in args.sample]
    spec.samples = args.samples or spec.samples
    spec.sampler = args.sampler if args.sampler != "lhs" else spec.sampler
    spec.seeds = args.seeds or spec.seeds
    if args.seed is not None:
        spec.base_seed = args.seed
    info = run_sweep(
        cfg,
        spec,
        args.out,
        workers=args.workers,
        scheduler=args.scheduler,
        resume=args.resume,
        fresh=args.fresh,
        batch=args.batch,
        progress=not args.no_progress,
    )
    if args.json:
        print(strict_json.dumps(info))
    else:
        c, t = info["counts"], info["timing"]
        print(
            f"gpcemu sweep: {info['runs']} runs ({c['ok']} ok, {c['saturated']} saturated, "
            f"{c['failed']} failed) in {t['total_s']:.1f} s on {t['workers']} workers; "
            f"wrote {args.out}/{', '.join(info['files'])}"
        )
    return 0


def _cmd_tune(args) -> int:
    import itertools

    from host_tools.campaigns.axes import grid_axis
    from host_tools.campaigns.objective import AGGREGATES, parse_objective
    from host_tools.campaigns.tune import SEARCH, base_problem, param, run_tune
    from host_tools.experiments.paper import experiments

    flags = _base_flags(args)
    flags["sim.controller"] = flags["sim.controller"] or "fixed"
    flags["sim.plant"] = flags["sim.plant"] or "emulated"
    cfg = resolve(args.preset, args.config, args.overrides, flags)
    _campaign_checks(args)
    if args.aggregate not in AGGREGATES:
        raise UsageError(f"--aggregate '{args.aggregate}' (allowed: {', '.join(AGGREGATES)})")
    if not 1 <= args.trials <= 100_000:
        raise UsageError(f"--trials {args.trials} (allowed: 1 to 100000)")
    if not 0 <= args.seed < 2**32:
        raise UsageError(f"--seed {args.seed} (allowed: 0 to 2^32 - 1)")
    if not 0 <= args.max_overshoot <= 1000:
        raise UsageError(f"--max-overshoot {args.max_overshoot:g} (allowed: 0 to 1000)")
    scen = [x.strip() for x in args.scenarios.split(",")]
    if not scen or any(x not in SCENARIOS for x in scen):
        raise UsageError(f"--scenarios '{args.scenarios}' (allowed: {', '.join(SCENARIOS)})")
    axes = [grid_axis(t, "--robust") for t in args.robust or ["plant.inertia_factor=0.5,1,2"]]
    conditions = [
        dict(c) | {"scenario.name": sc}
        for c in itertools.product(*(tuple((a.key, v) for v in a.values) for a in axes))
        for sc in scen
    ]
    for c in conditions:  # every condition of the set is a valid configuration
        with_values(cfg, c, source="--robust")
    space = {p.key: p for p in SEARCH}
    space.update({p.key: p for p in map(param, args.param)})
    problem = base_problem(
        cfg, parse_objective(args.objective), args.aggregate, args.max_overshoot, conditions
    )
    info = run_tune(
        problem,
        list(space.values()),
        args.out,
        trials=args.trials,
        seed=args.seed,
        batch=args.batch or 8,
        workers=args.workers,
        scheduler=args.scheduler,
        resume=args.resume,
        fresh=args.fresh,
        progress=not args.no_progress,
        paper_experiments=experiments(),
    )
    if args.json:
        print(strict_json.dumps(info))
    else:
        b = info["best"]
        print(
            f"gpcemu tune: {info['trials']} trials ({info['feasible']} feasible); best trial "
            f"{b['number']}: objective {b['objective']:.6g}, {info['ratio']:.3f} of the base's "
            f"{info['base']['objective']:.6g}"
        )
        for k, v in b["params"].items():
            print(f"  {k} = {_fmt(v)} (base {_fmt(info['base']['params'][k])})")
        print(f"wrote {args.out}/{', '.join(info['files'])}")
    if not info["best"]["feasible"]:
        print(
            "gpcemu tune: no trial met the constraints; best.toml is the least violating "
            "(more --trials or wider --param ranges)",
            file=sys.stderr,
        )
        return 1
    return 0


def _cmd_quantize(args) -> int:
    from host_tools.build import pwm_map_table
    from host_tools.design.quantize import error_bound, quantize, table

    cfg = resolve(args.preset, args.config, args.overrides)
    qz = quantize(cfg)
    tab = table(qz)
    tab["error_bound"] = error_bound(qz, cfg)
    tab["pwm_map"] = pwm_map_table(cfg)
    if not 0 <= args.check_steps <= 10_000_000:
        raise UsageError(f"--check-steps {args.check_steps} (allowed: 0 to 10000000)")
    if args.check_steps:
        from host_tools.design.bound_check import observed_error

        tab["observed_error"] = observed_error(cfg, qz, args.check_steps)
    if args.json:
        print(strict_json.dumps({"config": cfg.to_dict(), "quantization": tab}))
        return 0
    c = cfg.controller
    print(
        f"gpcemu quantize: correction {c.correction}, p={c.p}; rate format {tab['rate_format']}"
        f", row-error format {tab['row_error_format']}, code format {tab['code_format']}"
    )
    print(
        f"  {'constant':<8} {'n':>3} {'largest value':>15} {'format':>6} {'stored':>12}"
        f" {'max abs err':>11} {'max rel err':>11}"
    )
    for r in tab["constants"]:
        print(
            f"  {r['name']:<8} {r['n']:>3} {r['value']:>15.8g} {r['q']:>6} {r['stored']:>12}"
            f" {r['abs_err']:>11.3g} {r['rel_err']:>11.3g}"
        )
    print(f"  {'signal':<9} {'range':>14} {'format':>6} {'LSB':>12} unit")
    for r in tab["signals"]:
        print(
            f"  {r['name']:<9} {'+-' + format(r['range'], '.6g'):>14} {r['q']:>6}"
            f" {r['lsb']:>12.4g} {r['unit']}"
        )
    print("  shifts: " + ", ".join(f"{k} {v}" for k, v in tab["shifts"].items()))
    print(
        "  64-bit accumulator use (bound / 2^63): "
        + ", ".join(f"{k} {v:.3g}" for k, v in tab["accumulator_use"].items())
    )
    b = tab["error_bound"]
    print(
        f"  per-step bound, firmware vs float64 reference from the same state: "
        f"{b['u_code']:.4g} code internal, {b['code']:.0f} code at the output"
    )
    pm = tab["pwm_map"]
    print(
        f"  PWM compare map: CMPA = clamp(({pm['offset']} - sat16(code) * {pm['gain']}) >>> "
        f"{pm['shift']}, 0, {pm['tbprd']}), {pm['acc_bits']}-bit accumulator; "
        + (
            "exact (the rational ideal for every code)"
            if pm["exact"]
            else f"worst {pm['worst_ticks']} tick ({pm['worst_volts']:.3g} V) from the rational "
            f"ideal {pm['ideal_ticks_per_code']}"
        )
    )
    if "observed_error" in tab:
        o = tab["observed_error"]
        print(
            f"  observed over {o['steps']} steps: {o['u_code']:.4g} code internal "
            f"({o['u_code'] / b['u_code']:.2f} of the bound), {o['code']:.0f} code at the output"
        )
    return 0


def _cmd_bench(args) -> int:
    if not 0.01 <= args.seconds <= 600:
        raise UsageError(f"--seconds {args.seconds:g} (allowed: 0.01 to 600)")
    if not 1 <= args.repeats <= 100:
        raise UsageError(f"--repeats {args.repeats} (allowed: 1 to 100)")
    _check_out_dir(args.out)
    from host_tools.experiments.bench import bench_all, markdown

    if not 0 <= args.campaign_runs <= 100_000:
        raise UsageError(f"--campaign-runs {args.campaign_runs} (allowed: 0 to 100000)")
    res = bench_all(args.seconds, args.repeats, campaign_runs=args.campaign_runs)
    md = markdown(res)
    with output_folder(args.out) as tmp:
        with open(os.path.join(tmp, "bench.json"), "w") as fh:
            fh.write(strict_json.dumps(res))
        with open(os.path.join(tmp, "bench.md"), "w") as fh:
            fh.write(md)
    if args.json:
        print(strict_json.dumps(res))
    else:
        print(md, end="")
        print(f"wrote {args.out}/bench.json and {args.out}/bench.md")
    return 0


def _cmd_codegen(args) -> int:
    cfg = resolve(args.preset, args.config, args.overrides)
    _check_out_dir(args.out)
    from host_tools.design.quantize import quantize
    from host_tools.handoff.bundle import write_bundle

    quantize(cfg)  # a design that does not quantise: exit 2
    if args.prove:
        from host_tools.handoff.prove import missing_frama_c

        if missing_frama_c():
            raise UsageError("--prove needs frama-c (allowed: install it, make setup-tools)")
    info = write_bundle(cfg, args.out)
    if args.prove:
        from host_tools.handoff.prove import MACHDEPS, prove

        info["proof"] = [prove(args.out, m) for m in MACHDEPS]
    if args.json:
        print(strict_json.dumps(info))
    else:
        print(
            f"gpcemu codegen: wrote {', '.join(info['files'])} ({info['vectors']} vectors) "
            f"to {args.out}; `make -C {args.out} test` builds and checks them"
        )
        for pr in info.get("proof", []):
            print(
                f"  Frama-C EVA, machine {pr['machdep']}: {pr['alarms']} alarms: "
                f"{pr['verdict']} for every input sequence ({pr['seconds']:.0f} s)"
            )
    proved = all(pr["alarms"] == 0 for pr in info.get("proof", []))
    return 0 if proved else 1


def _cmd_hdl(args) -> int:
    from host_tools.fpga.bundle import write_bundle
    from host_tools.fpga.tools import lint, missing_tools, synth

    cfg = resolve(args.preset, args.config, args.overrides)
    if not 100 <= args.periods <= 10_000_000:
        raise UsageError(f"--periods {args.periods} (allowed: 100 to 10000000)")
    if not 0 <= args.seed < 2**32:
        raise UsageError(f"--seed {args.seed} (allowed: 0 to 2^32 - 1)")
    _check_out_dir(args.out)
    info = write_bundle(cfg, args.out, args.periods, args.seed)
    missing = missing_tools()
    if missing:
        info.update(lint=None, synth=None, tools_missing=missing)
    else:
        info.update(lint=lint(args.out), synth=synth(args.out))
    if args.json:
        print(strict_json.dumps(info))
        return 0
    print(
        f"gpcemu hdl: wrote {', '.join(info['files'])} to {args.out}; "
        f"`make -C {args.out} test` co-simulates it against the emulator"
    )
    if missing:
        print(
            f"  lint and synthesis skipped: {', '.join(missing)} not found "
            f"(make setup-tools installs them)"
        )
    else:
        print(f"  verilator --lint-only -Wall: {len(info['lint'])} warnings")
        for target, r in info["synth"].items():
            print(
                f"  yosys {target}: {r['flip_flops']} flip-flops, {r['luts']} LUT4"
                + (f", {r['carry']} carry cells" if r["carry"] else "")
            )
    return 0


def _cmd_paper(args) -> int:
    _check_out_dir(args.out)
    from host_tools.experiments.paper import run_paper

    with output_folder(args.out) as tmp:
        run_paper(tmp)
    with open(os.path.join(args.out, "report.md")) as fh:
        print(fh.read(), end="")
    print(f"wrote {args.out}/report.md, paper.json and the figures")
    return 0


def _cmd_sil(args) -> int:
    if not 1000 <= args.steps <= 100_000_000:
        raise UsageError(f"--steps {args.steps} (allowed: 1000 to 100000000)")
    from host_tools.handoff.silrun import run_sil

    res = run_sil(args.steps)
    if args.json:
        print(strict_json.dumps(res))
    else:
        print(
            f"gpcemu sil: {res['steps']} steps, {res['mismatches']} mismatches "
            f"(presets {', '.join(res['presets'])}; scenarios {', '.join(res['scenarios'])}"
            f" on the {' and '.join(res['plants'])} plants; inputs at the range limits)"
        )
        for part in res["parts"]:
            print(
                f"  {part['preset']:<12} {part['what']:<17} {part['steps']:>8} steps "
                f"{part['mismatches']:>3} mismatches"
            )
    return 0 if res["mismatches"] == 0 else 1


def _run(args) -> int:
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)  # a numpy warning is a bug: exit 70
        return {
            "simulate": _cmd_simulate,
            "sweep": _cmd_sweep,
            "tune": _cmd_tune,
            "quantize": _cmd_quantize,
            "bench": _cmd_bench,
            "codegen": _cmd_codegen,
            "hdl": _cmd_hdl,
            "sil": _cmd_sil,
            "paper": _cmd_paper,
        }[args.command](args)


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``gpcemu`` console script. Ctrl-C and SIGTERM end the command
    with one line and exit 130 or 143; outputs written so far are discarded, the previous
    ones kept (:mod:`host_tools.outputs`)."""
    in_main = threading.current_thread() is threading.main_thread()
    forget_signals()
    previous = (
        (signal.signal(signal.SIGTERM, on_signal), signal.signal(signal.SIGINT, on_signal))
        if in_main
        else None
    )
    try:
        args = _parser().parse_args(argv)
        return _run(args)

    except ConfigError as exc:
        print(f"gpcemu: error: {exc}", file=sys.stderr)
        return 2
    except ToolError as exc:
        print(f"gpcemu: error: {str(exc).splitlines()[0]}", file=sys.stderr)
        return 1
    except BrokenPipeError:  # `gpcemu ... | head`: the reader left, not an error
        sys.stderr.close()
        return 0
    except KeyboardInterrupt:
        print("gpcemu: interrupted", file=sys.stderr)
        return 130
    except Terminated:
        print("gpcemu: interrupted (terminated)", file=sys.stderr)
        return 143
    except Exception as exc:  # the last resort: a bug, never a traceback
        text = str(exc).splitlines()[0] if str(exc) else ""
        print(
            f"gpcemu: internal error: {type(exc).__name__}: {text}; "
            f"please report it with the command",
            file=sys.stderr,
        )
        return INTERNAL_ERROR
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous[0])
            signal.signal(signal.SIGINT, previous[1])


if __name__ == "__main__":
    sys.exit(main())
