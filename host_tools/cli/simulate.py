"""``gpcemu simulate``: one closed-loop experiment."""

from __future__ import annotations

import os

from gpcemu.cli import options as o
from gpcemu.cli.common import UsageError, base_flags, check_out_dir, metric_lines
from gpcemu.output import strict_json
from gpcemu.output.folders import check_file_writable, output_folder
from gpcemu.output.manifest import MANIFEST

HELP = "run one closed-loop experiment"
OPTIONS = (
    *o.COMMON,
    *o.BASE,
    o.out("write traces/NAME.npy and plot.png here"),
    o.Opt(
        "--vcd",
        "write the window's waveforms as VCD (PWM counter, compares, switch drives, bridge, "
        "motor, ISR; emulated plant)",
        metavar="FILE",
    ),
    o.Opt(
        "--vcd-window",
        "the VCD's span in seconds, one control period by default",
        metavar="T0:T1",
        default="0.02:0.021",
    ),
)


def _vcd_window(text: str) -> tuple[float, float]:
    try:
        t0, t1 = (float(x) for x in text.split(":"))
    except ValueError:
        raise UsageError(f"--vcd-window '{text}' (allowed: T0:T1 in seconds)") from None
    if not 0.0 <= t0 < t1:
        raise UsageError(f"--vcd-window '{text}' (allowed: 0 <= T0 < T1)")
    return t0, t1


OWN_ENTRIES = ("traces", "plot.png", "carrier.png")
"""What ``simulate --out`` writes at the folder's top level."""


def _vcd_inside(vcd: str, out: str | None) -> str | None:
    """The VCD's path inside ``--out`` when it lies there (it is then written into the
    folder with the rest, and listed in its manifest), else None; a VCD at a name the
    folder's own files take is refused."""
    if out is None:
        return None
    rel = os.path.relpath(os.path.realpath(vcd), os.path.realpath(out))
    if rel.split(os.sep)[0] == os.pardir:
        return None
    if rel == os.curdir or rel.split(os.sep)[0] in (*OWN_ENTRIES, MANIFEST):
        raise UsageError(
            f"--vcd '{vcd}' is where --out writes its own {rel} (allowed: another file "
            f"name, inside --out or anywhere else)"
        )
    return rel


def run(args) -> int:
    from gpcemu.core.build import n_samples
    from gpcemu.core.config import resolve
    from gpcemu.core.plan import rules  # at run: the configuration's rules load the design

    flags = base_flags(args)
    cfg = rules(resolve(args.preset, args.config, args.overrides, flags))
    check_out_dir(args.out)
    vcd_ticks = None
    vcd_rel = None
    if args.vcd is not None:
        window, vcd_ticks, vcd_rel = _vcd_request(args, cfg)
        cfg = rules(resolve(args.preset, args.config, args.overrides, {**flags, **window}))
    from gpcemu.core.simulate import simulate

    if args.out is not None:
        run = _simulate_into(args.out, cfg, vcd_rel, vcd_ticks)
    else:
        run = simulate(cfg)
    if vcd_rel is None:
        _write_vcd(args.vcd, cfg, run, vcd_ticks)
    if args.json:
        print(strict_json.dumps({"config": cfg.to_dict(), "metrics": run.metrics}))
    else:
        c = cfg.controller
        print(
            f"gpcemu simulate: scenario {cfg.scenario.name}, correction {c.correction}, "
            f"p={c.p}, alpha={c.alpha}, lambda={c.lam:g}, {cfg.sim.controller} controller, "
            f"{cfg.sim.plant} plant, {n_samples(cfg)} steps"
        )
        print("\n".join(metric_lines(run.metrics)))
        if args.out is not None:
            extra = " and carrier.png" if run.carrier is not None and run.carrier.size else ""
            print(f"wrote {args.out}/traces/*.npy, plot.png{extra}")
        if args.vcd is not None:
            print(f"wrote {args.vcd} ({args.vcd_window} s)")
    return 0


def _vcd_request(args, cfg) -> tuple[dict, tuple[int, int], str | None]:
    """``--vcd`` checked against the run ``cfg``: the keys that trace its carrier periods,
    its window in clock ticks, and its path inside ``--out`` (None: outside)."""
    from gpcemu.core.build import pwm
    from gpcemu.core.config import duration_s

    if not args.vcd:
        check_file_writable(args.vcd, "--vcd")  # refuses the empty path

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
        raise UsageError(f"--vcd-window spans {k1 - k0} carrier periods (allowed: at most 1000)")
    vcd_rel = _vcd_inside(args.vcd, args.out)
    if vcd_rel is None:
        check_file_writable(args.vcd, "--vcd")
    window = {
        "sim.carrier_trace_start_s": k0 * p.period_ticks / p.clock_hz,
        "sim.carrier_trace_periods": k1 - k0,
    }
    return window, (round(t0 * p.clock_hz), round(t1 * p.clock_hz)), vcd_rel


def _simulate_into(out: str, cfg, vcd_rel: str | None, vcd_ticks):
    """The run of ``cfg``, its traces, plots (and a VCD inside it) written whole to ``out``."""
    import numpy as np

    from gpcemu.core.build import n_samples
    from gpcemu.core.simulate import IN_MEMORY_MAX_SAMPLES, simulate
    from gpcemu.experiments.plots import plot_carrier, plot_run

    with output_folder(out) as tmp:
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
        if vcd_rel is not None:
            os.makedirs(os.path.dirname(os.path.join(tmp, vcd_rel)), exist_ok=True)
            _write_vcd(os.path.join(tmp, vcd_rel), cfg, run, vcd_ticks)
    return run


def _write_vcd(path, cfg, run, vcd_ticks) -> None:
    if vcd_ticks is None or run.carrier is None:
        return
    from gpcemu.core.build import hardware
    from gpcemu.fpga.vcd import write_vcd

    write_vcd(path, hardware(cfg), run.code, run.carrier, *vcd_ticks)
