"""``gpcemu paper``: every experiment of the paper's Section IV, reproduced.

Each run is the fixed-point firmware on the emulated hardware, with the float64
reference and the single-precision firmware on the same hardware beside it
(:mod:`gpcemu.experiments.paper_arithmetic` weighs the two firmwares against the reference).
Each experiment's table sets our numbers next to the paper's
(:data:`gpcemu.experiments.paper_cases.PAPER`: the values that survive,
``docs/paper-notes.md``, "What the paper gives") with the ratio; a value the paper lost is
shown as "lost". No number in the report is typed in: every one comes from a run or from
``PAPER``. The experiments themselves, and how a case runs, are
:mod:`gpcemu.experiments.paper_cases`.
"""

from __future__ import annotations

import os
import sys
import time

from gpcemu.core.config import resolve
from gpcemu.core.hardware_rules import design_shape
from gpcemu.experiments.paper_arithmetic import section
from gpcemu.experiments.paper_cases import (
    INERTIAS,
    PAPER,
    PRESETS,
    Experiment,
    experiments,
    run_case,
    run_readings,
)
from gpcemu.experiments.paper_plots import plot_experiment
from gpcemu.output import strict_json
from gpcemu_emulator.gyro import noise_sigma_dps


def _fmt(v) -> str:
    if v is None:
        return "-"
    if isinstance(v, int) or (isinstance(v, float) and v.is_integer() and abs(v) >= 100):
        return f"{v:.0f}"
    return f"{v:.4g}"


def table(exp: Experiment) -> list[str]:
    """One row per configuration; the paper and ratio columns only for the metrics of
    which the paper kept a value in this experiment."""
    kept = {m for c in exp.cases for m in PAPER.get((exp.key, c.label), {})}
    head = ["configuration"]
    for m in exp.metrics:
        head += [f"{m} (fixed)", "(float64)", "(float32)"]
        head += ["paper", "ratio"] if m in kept else []
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for c in exp.cases:
        row = [c.label]
        paper = PAPER.get((exp.key, c.label), {})
        for m in exp.metrics:
            ours = c.fixed.metrics.get(m)
            f32 = "-" if c.f32 is None else _fmt(c.f32.metrics.get(m))
            row += [_fmt(ours), _fmt(c.ref.metrics.get(m)), f32]
            if m in kept:
                pv = paper.get(m)
                row.append("lost" if pv is None else _fmt(pv))
                row.append("-" if pv in (None, 0.0) or ours is None else f"{ours / pv:.2f}")
        lines.append("| " + " | ".join(row) + " |")
    return lines


def noise_note(exp: Experiment) -> list[str]:
    """For the hardware runs: the gyro noise against the 2 % band, from the config."""
    cfg = exp.cases[0].fixed.config
    if cfg.gyro.arw_deg_rth == 0:
        return []
    sigma = noise_sigma_dps(cfg.gyro.arw_deg_rth, 1.0 / cfg.sim.ts_s)
    head = (
        f"Gyro noise: ARW {cfg.gyro.arw_deg_rth:g} deg/sqrt(h), sigma {sigma:.3g} deg/s "
        f"per sample; dead band {cfg.pwm.dead_band_ticks} ticks. "
    )
    if cfg.scenario.name == "rocking":
        return [
            "",
            head + "The measured residual includes that noise: its amplitude (half "
            "the peak-to-peak) is set by the noise peaks, the RMS and the jitter much less.",
        ]
    band = 0.02 * cfg.scenario.square_amplitude_dps
    return [
        "",
        head + f"The 2 % band (+-{band:.3g} deg/s) is {band / sigma:.1f} sigma, so "
        "single noise samples leave it long after the response has settled: read the 5 % "
        "band here.",
    ]


def claims(exps: dict) -> list[str]:
    """The paper's claims, checked against the runs (fixed point), said plainly."""
    out = []
    f3 = {c.label: c.fixed.metrics["settling_time_2pct_ms"] for c in exps["fig3"].cases}
    best = min(f3, key=lambda k: f3[k])
    out.append(
        f"- Fig. 3: the integral correction settles fastest (2 % band): "
        f"{'confirmed' if best == 'integral' else 'NOT confirmed'} "
        f"({', '.join(f'{k} {v:.1f} ms' for k, v in f3.items())})."
    )
    f4 = {c.label: c.fixed.metrics for c in exps["fig4"].cases}
    ok = f4["proposed"]["settling_time_2pct_ms"] < f4["conventional"]["settling_time_2pct_ms"]
    out.append(
        f"- Fig. 4: `proposed` settles faster than `conventional`: "
        f"{'confirmed' if ok else 'NOT confirmed'} "
        f"({f4['proposed']['settling_time_2pct_ms']:.1f} ms against "
        f"{f4['conventional']['settling_time_2pct_ms']:.1f} ms)."
    )
    os_ = f4["proposed"]["overshoot_pct"]
    inside = " (inside the 2 % band, so the settling time is unaffected)" if os_ < 2 else ""
    out.append(
        f"- Fig. 4: `proposed` has no overshoot: "
        f"{'confirmed' if os_ < 0.1 else 'NOT confirmed'}: the emulation overshoots "
        f"by {os_:.2f} %{inside}."
    )
    for key in ("rock_2deg_1hz", "rock_5deg_1hz", "rock_2deg_2hz"):
        amps = {
            c.label: c.fixed.metrics["rate_amplitude_dps"]
            for c in exps[key].cases
            if c.label in PRESETS
        }
        lowest = min(amps, key=lambda k: amps[k])
        out.append(
            f"- {exps[key].title.split(':')[0]}: the rate fluctuation is lowest for "
            f"`proposed`: {'confirmed' if lowest == 'proposed' else 'NOT confirmed'} "
            f"({', '.join(f'{k} {v:.4g}' for k, v in amps.items())} deg/s)."
        )
    f8 = [c for c in exps["fig8"].cases if "qp" not in c.label]
    settle = all(c.fixed.metrics["settling_time_2pct_ms"] is not None for c in f8)
    peak = max(c.fixed.metrics["code_peak"] for c in f8)
    out.append(
        f"- Fig. 8: every load inertia of the sweep settles: "
        f"{'confirmed' if settle else 'NOT confirmed'}; the code stays within +-12000 "
        f"(peak {peak:.0f}); from 3x the inertia the code saturates and overshoot grows "
        f"(see the table)."
    )
    return out + constrained_claims(exps)


def constrained_claims(exps: dict) -> list[str]:
    """What the constrained controller (the paper's future work) changes, prices
    included, against the floors it was built for (fixed point, emulated loop)."""
    f4 = {c.label: c.fixed.metrics for c in exps["fig4"].cases}
    base, inp, env = f4["proposed"], f4["proposed qp inputs"], f4["proposed qp envelope"]
    out = [
        f"- Constrained GPC (Section V's future work: the plan optimised under the code and "
        f"increment bounds of every move; then a soft envelope on every predicted rate at "
        f"+1 % of the step), Fig. 4: overshoot {base['overshoot_pct']:.2f} % (`proposed`), "
        f"{inp['overshoot_pct']:.2f} % (input bounds alone), {env['overshoot_pct']:.2f} % "
        f"(with the envelope); 2 % settling {base['settling_time_2pct_ms']:.1f}, "
        f"{inp['settling_time_2pct_ms']:.1f}, {env['settling_time_2pct_ms']:.1f} ms."
    ]
    by = {c.label: c.fixed.metrics for c in exps["fig8"].cases}
    worst = max(by[f"proposed qp envelope J x{f:g}"]["overshoot_pct"] for f in INERTIAS)
    clamp3, env3 = by["proposed J x3"], by["proposed qp envelope J x3"]
    ratio = env3["settling_time_2pct_ms"] / clamp3["settling_time_2pct_ms"]
    low = [
        f"{f:g}x {by[f'proposed qp envelope J x{f:g}']['settling_time_2pct_ms']:.0f} ms "
        f"against {by[f'proposed J x{f:g}']['settling_time_2pct_ms']:.0f}"
        for f in INERTIAS
        if by[f"proposed qp envelope J x{f:g}"]["settling_time_2pct_ms"]
        > by[f"proposed J x{f:g}"]["settling_time_2pct_ms"]
    ]
    met = lambda ok: "met" if ok else "NOT met"
    s3, c3 = env3["settling_time_2pct_ms"], clamp3["settling_time_2pct_ms"]
    below = "below" if env3["itse"] < clamp3["itse"] else "NOT below"
    out.append(
        f"- Constrained, Fig. 8 with the envelope: the largest overshoot over 0.5x to 4x "
        f"the inertia is {worst:.2f} % (floor 2 %: {met(worst <= 2.0)}); at 3x the 2 % "
        f"settling is {s3:.1f} ms, {ratio:.2f} of the clamp's {c3:.1f} ms (floor 0.6: "
        f"{met(ratio <= 0.6)}), ITSE {env3['itse']:.4g} against {clamp3['itse']:.4g} "
        f"({below}). The price: slower where the clamp did not overshoot"
        + (f" ({', '.join(low)})" if low else " (none here)")
        + "; the step's C28x cycles are in `gpcemu bench`."
    )
    for key in ("rock_2deg_1hz", "rock_5deg_1hz", "rock_2deg_2hz"):
        amps = {c.label: c.fixed.metrics["rate_amplitude_dps"] for c in exps[key].cases}
        out.append(
            f"- Constrained, {exps[key].title.split(':')[0]}: rate amplitude "
            f"{amps['proposed qp inputs']:.4g} (input bounds), "
            f"{amps['proposed qp envelope']:.4g} deg/s (envelope; no set-point step, so it "
            f"is not active) against {amps['proposed']:.4g} (`proposed`)."
        )
    return out + [certificate_claim(exps)]


def certificate_claim(exps: dict) -> str:
    """The constrained step's a posteriori certificate over every constrained run of the
    paper, each arithmetic that ran (``gpcemu.core.qp_periods``): the periods whose
    predicted rates it does not certify within ``controller.qp_rate_tol_dps``."""
    parts = []
    for name, pick in (("fixed point", "fixed"), ("float32", "f32"), ("float64", "ref")):
        runs = [
            getattr(c, pick)
            for e in exps.values()
            for c in e.cases
            if getattr(c, pick) is not None and "qp_uncertified_periods" in getattr(c, pick).metrics
        ]
        ms = [r.metrics for r in runs if r.metrics["qp_uncertified_periods"] is not None]
        if not ms:
            continue
        bad = sum(m["qp_uncertified_periods"] for m in ms)
        n = sum(r.t_s.size for r in runs if r.metrics["qp_uncertified_periods"] is not None)
        worst = max(m["qp_worst_rate_bound_dps"] for m in ms)
        parts.append(
            f"{name}: {bad} of {n} periods over {len(ms)} runs uncertified, the worst bound "
            f"{worst:.3g} deg/s"
        )
    tol = next(
        c.fixed.config.controller.qp_rate_tol_dps
        for e in exps.values()
        for c in e.cases
        if c.fixed is not None and c.fixed.config.controller.constraints == "qp"
    )
    floor = "met" if all(p.split(": ")[1].startswith("0 of") for p in parts) else "NOT met"
    return (
        f"- Constrained, the a posteriori certificate in every period of every constrained "
        f"run (the plan within {tol:g} deg/s of the optimum's predicted rates; floor: every "
        f"period, {floor}): " + "; ".join(parts) + "."
    )


def report(exps: list[Experiment], readings: list[dict], elapsed_s: float, arith: list[str]) -> str:
    byk = {e.key: e for e in exps}
    out = [
        "# The paper's experiments, reproduced",
        "",
        "Fixed-point firmware on the emulated hardware (20 kHz PWM, DC torque motor, gyro); "
        "the float64 reference and the single-precision firmware (float32, the C28x FPU's "
        "arithmetic) on the same hardware beside it. The paper's values are those "
        "that survive in its text (docs/paper-notes.md in the gpcemu repository); "
        '"lost" marks a value that did not survive; ratio = ours (fixed) / paper.',
        "",
        f"Generated by `gpcemu paper` in {elapsed_s:.1f} s.",
        "",
        "## The paper's claims",
        "",
    ]
    out += claims(byk)
    out += arith
    for e in exps:
        out += ["", f"## {e.title}", ""] + table(e) + noise_note(e)
    out += [
        "",
        "## Readings of ambiguous points, run both ways (fixed point, 5 deg/s step)",
        "",
        "| point | reading | settling 2 % ms | settling 5 % ms | rise ms | overshoot % | "
        "saturations |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in readings:
        m = r["metrics"]
        out.append(
            f"| {r['point']} | {r['reading']} | {_fmt(m['settling_time_2pct_ms'])} | "
            f"{_fmt(m['settling_time_5pct_ms'])} | {_fmt(m['rise_time_ms'])} | "
            f"{_fmt(m['overshoot_pct'])} | {_fmt(m['saturations'])} |"
        )
    out += ["", "Figures: " + ", ".join(f"`{e.key}.png`" for e in exps) + "."]
    return "\n".join(out) + "\n"


def run_paper(out_dir: str, progress=None) -> dict:
    """Run everything, write report.md, paper.json and the figures into ``out_dir``;
    a progress line per experiment to ``progress`` (default: stderr)."""
    progress = progress or sys.stderr
    t0 = time.perf_counter()
    exps = experiments()
    total = len(exps) + 1
    for i, e in enumerate(exps, 1):
        for c in e.cases:
            run_case(c)
        print(
            f"[{i}/{total}] {e.title}: {len(e.cases)} configurations, "
            f"{time.perf_counter() - t0:.1f} s",
            file=progress,
            flush=True,
        )
    readings = run_readings()
    print(
        f"[{total}/{total}] readings of ambiguous points, run both ways, "
        f"{time.perf_counter() - t0:.1f} s",
        file=progress,
        flush=True,
    )
    os.makedirs(out_dir, exist_ok=True)
    for e in exps:
        plot_experiment(e, os.path.join(out_dir, f"{e.key}.png"))
    arith, arith_data = section(exps, design_shape(resolve("proposed")))
    elapsed = time.perf_counter() - t0
    with open(os.path.join(out_dir, "report.md"), "w") as fh:
        fh.write(report(exps, readings, elapsed, arith))
    data = {
        "experiments": [
            {
                "key": e.key,
                "title": e.title,
                "runs": [
                    {
                        "label": c.label,
                        "config": c.fixed.config.to_dict(),
                        "metrics_fixed": c.fixed.metrics,
                        "metrics_float": c.ref.metrics,
                        "metrics_float32": None if c.f32 is None else c.f32.metrics,
                        "paper": PAPER.get((e.key, c.label)),
                    }
                    for c in e.cases
                ],
            }
            for e in exps
        ],
        "readings": readings,
        "fixed_against_float32": arith_data,
        "elapsed_s": elapsed,
    }
    with open(os.path.join(out_dir, "paper.json"), "w") as fh:
        fh.write(strict_json.dumps(data, indent=1))
    return data
