"""``gpcemu paper``: every experiment of the paper's Section IV, reproduced.

Each run is the fixed-point firmware on the emulated hardware, with the float64
reference and the single-precision firmware on the same hardware beside it
(:mod:`gpcemu.experiments.paper_f32` weighs the two firmwares against the reference).
Each experiment's table sets our numbers next to the paper's (``PAPER``: the values that
survive, ``docs/paper-notes.md``, "What the paper gives") with the ratio; a value the
paper lost is shown as "lost". No number in the report is typed in: every one comes from
a run or from ``PAPER``.
"""

from __future__ import annotations

import os
import sys
import time
from dataclasses import dataclass, field

from gpcemu.core import derived
from gpcemu.core.config import load_toml, resolve
from gpcemu.core.simulate import Run, simulate
from gpcemu.experiments.paper_f32 import section
from gpcemu.experiments.paper_plots import plot_experiment
from gpcemu.output import strict_json
from gpcemu_emulator.gyro import noise_sigma_dps

# The paper's surviving numbers (docs/paper-notes.md, "What the paper gives").
PAPER = {
    ("fig3", "integral"): {"settling_time_2pct_ms": 32.0, "rise_time_ms": 26.0},
    ("fig4", "proposed"): {
        "settling_time_2pct_ms": 29.0,
        "rise_time_ms": 24.0,
        "overshoot_pct": 0.0,
    },
    ("rock_2deg_1hz", "proposed"): {"rate_amplitude_dps": 0.01868, "jitter_rms_mil": 0.035},
    ("rock_2deg_1hz", "eps1.7"): {"rate_amplitude_dps": 0.02781, "jitter_rms_mil": 0.052},
    ("rock_2deg_1hz", "conventional"): {"rate_amplitude_dps": 0.02984, "jitter_rms_mil": 0.056},
    ("rock_5deg_1hz", "proposed"): {"rate_amplitude_dps": 0.0467, "jitter_rms_mil": 0.088},
    ("rock_5deg_1hz", "eps1.7"): {"rate_amplitude_dps": 0.06953, "jitter_rms_mil": 0.13},
    ("rock_5deg_1hz", "conventional"): {"rate_amplitude_dps": 0.0746, "jitter_rms_mil": 0.14},
    ("rock_2deg_2hz", "proposed"): {"rate_amplitude_dps": 0.1492, "jitter_rms_mil": 0.14},
    ("rock_2deg_2hz", "eps1.7"): {"rate_amplitude_dps": 0.222, "jitter_rms_mil": 0.208},
    ("rock_2deg_2hz", "conventional"): {"rate_amplitude_dps": 0.2374, "jitter_rms_mil": 0.223},
}

PRESETS = ("conventional", "eps1.7", "proposed")
INERTIAS = (0.5, 1.0, 1.5, 2.0, 3.0, 4.0)
HARDWARE = [
    f"{sec}.{key}={value!r}"
    for sec, values in load_toml("hardware").items()
    for key, value in values.items()
]
"""The hardware runs' settings: the shipped configuration ``hardware`` as ``--set``s."""
FIG3_EPS = ["controller.eps_slope=1.7"]  # [29] and the integral: eps = 1 + 1.7 (j - 1)
QP_INPUTS = ["controller.constraints='qp'"]
QP_ENVELOPE = [*QP_INPUTS, "controller.envelope='step'"]
CONSTRAINED = (("qp inputs", QP_INPUTS), ("qp envelope", QP_ENVELOPE))
"""The constrained controller (the paper's future work) beside `proposed`: the code and
increment bounds on every move, then with the soft output envelope at +1 % of the step."""


@dataclass
class Case:
    """One configuration of an experiment, run fixed-point and float64."""

    label: str
    preset: str
    sets: list = field(default_factory=list)
    flags: dict = field(default_factory=dict)
    fixed: Run | None = None
    ref: Run | None = None
    f32: Run | None = None  # the single-precision firmware


@dataclass
class Experiment:
    key: str
    title: str
    metrics: tuple
    cases: list


def experiments() -> list[Experiment]:
    """The paper's experiments, in its order."""
    step = {"scenario.name": "step", "scenario.duration_s": 0.3}
    corr = [
        Case(lab, "conventional", FIG3_EPS + [f"controller.correction='{c}'"], step)
        for lab, c in (
            ("none", "none"),
            ("[28] current", "current"),
            ("[29] weighted", "weighted"),
            ("integral", "integral"),
        )
    ]
    exps = [
        Experiment(
            "fig3",
            "Fig. 3 / Table 3: prediction corrections, objective (3) (q = 1)",
            (
                "settling_time_2pct_ms",
                "settling_time_5pct_ms",
                "rise_time_ms",
                "rise_time_10_90_ms",
                "overshoot_pct",
            ),
            corr,
        ),
        Experiment(
            "fig4",
            "Fig. 4 / Table 4: weights q(j) and eps(j)",
            (
                "settling_time_2pct_ms",
                "settling_time_5pct_ms",
                "rise_time_ms",
                "rise_time_10_90_ms",
                "overshoot_pct",
            ),
            [Case(p, p, [], step) for p in PRESETS]
            + [Case(f"proposed {lab}", "proposed", sets, step) for lab, sets in CONSTRAINED],
        ),
    ]
    for key, deg, hz in (
        ("rock_2deg_1hz", 2.0, 1.0),
        ("rock_5deg_1hz", 5.0, 1.0),
        ("rock_2deg_2hz", 2.0, 2.0),
    ):
        fl = {
            "scenario.name": "rocking",
            "scenario.rocking_amplitude_deg": deg,
            "scenario.rocking_freq_hz": hz,
            "scenario.duration_s": 6.0,
        }
        n = {"rock_2deg_1hz": 5, "rock_5deg_1hz": 6, "rock_2deg_2hz": 7}[key]
        exps.append(
            Experiment(
                key,
                f"Fig. {n}: rocking {deg:g} deg at {hz:g} Hz, set-point 0",
                ("rate_amplitude_dps", "rate_rms_dps", "jitter_rms_mil", "jitter_rms_urad"),
                [Case(p, p, [], fl) for p in PRESETS]
                + [Case(f"proposed {lab}", "proposed", sets, fl) for lab, sets in CONSTRAINED],
            )
        )
    exps.append(
        Experiment(
            "fig8",
            "Fig. 8 / Table 5: load inertia J_L x factor, model and parameters unchanged",
            ("settling_time_2pct_ms", "rise_time_ms", "overshoot_pct", "code_peak", "saturations"),
            [
                Case(f"{p} J x{f:g}", p, [f"plant.inertia_factor={f}"], step)
                for p in PRESETS
                for f in INERTIAS
            ]
            + [
                Case(
                    f"proposed {lab} J x{f:g}",
                    "proposed",
                    [*sets, f"plant.inertia_factor={f}"],
                    step,
                )
                for lab, sets in CONSTRAINED
                for f in INERTIAS
            ],
        )
    )
    sq = {"scenario.name": "square", "scenario.duration_s": 8.0}
    rk = {"scenario.name": "rocking", "scenario.duration_s": 6.0}
    exps.append(
        Experiment(
            "fig9",
            "Fig. 9 (hardware): square wave +-5 deg/s, 4 s period, gyro noise and dead band on",
            (
                "settling_time_2pct_ms",
                "settling_time_5pct_ms",
                "rise_time_ms",
                "rise_time_10_90_ms",
                "overshoot_pct",
            ),
            [Case(p, p, list(HARDWARE), sq) for p in PRESETS],
        )
    )
    exps.append(
        Experiment(
            "fig10",
            "Fig. 10 (hardware): rocking 2 deg at 1 Hz, gyro noise and dead band on",
            ("rate_amplitude_dps", "rate_rms_dps", "jitter_rms_mil"),
            [Case(p, p, list(HARDWARE), rk) for p in PRESETS],
        )
    )
    return exps


def run_case(c: Case) -> None:
    for controller in ("fixed", "float", "float32"):
        cfg = resolve(
            c.preset,
            overrides=c.sets,
            flags={**c.flags, "sim.controller": controller, "sim.plant": "emulated"},
        )
        run = simulate(cfg)
        if controller == "fixed":
            c.fixed = run
        elif controller == "float":
            c.ref = run
        else:
            c.f32 = run


READINGS = [
    (
        "q index origin (docs/paper-notes.md, reading 2)",
        "proposed",
        [
            ("q_1 = 1.1 (rows j = 1..p, the project's reading)", []),
            ("q_1 = 1 (the sum of eq. (4) from 0)", ["controller.q_index_origin=1"]),
        ],
    ),
    (
        "eps index origin",
        "proposed",
        [
            ("eps_1 = 1 (the project's reading)", []),
            ("eps_1 = 4.4 (eps = 1 + 3.4 j)", ["controller.eps_index_origin=0"]),
        ],
    ),
    (
        "prediction error reference (docs/paper-notes.md, reading 3)",
        "proposed",
        [
            ("against the corrected prediction (the project's reading)", []),
            ("against the model's prediction alone", ["controller.error_reference='model'"]),
        ],
    ),
]


def run_readings() -> list[dict]:
    """The ambiguous points run both ways (fixed point, emulated, 5 deg/s step)."""
    out = []
    for point, preset, alts in READINGS:
        for label, sets in alts:
            run = simulate(
                resolve(
                    preset,
                    overrides=sets,
                    flags={
                        "sim.controller": "fixed",
                        "scenario.name": "step",
                        "scenario.duration_s": 0.3,
                    },
                )
            )
            out.append({"point": point, "reading": label, "sets": sets, "metrics": run.metrics})
    return out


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
    arith, arith_data = section(exps, derived.design_shape(resolve("proposed")))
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
