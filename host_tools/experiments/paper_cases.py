"""The experiments of ``gpcemu paper``: the paper's surviving numbers, every experiment's
configurations (:class:`Case`, :class:`Experiment`), the readings of what the paper left
open, and how each case runs (the fixed-point firmware, the float64 reference and the
single-precision firmware, each on the emulated hardware). The report is
:mod:`gpcemu.experiments.paper`."""

from __future__ import annotations

from dataclasses import dataclass, field

from gpcemu.core.config import load_toml, resolve
from gpcemu.core.simulate import Run, simulate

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


STEP_METRICS = (
    "settling_time_2pct_ms",
    "settling_time_5pct_ms",
    "rise_time_ms",
    "rise_time_10_90_ms",
    "overshoot_pct",
)
"""The figures the paper's step responses report."""


def experiments() -> list[Experiment]:
    """The paper's experiments, in its order."""
    step = {"scenario.name": "step", "scenario.duration_s": 0.3}
    return [*_step_experiments(step), *_rocking_experiments(), _inertia(step), *_hardware()]


def _with_constrained(fl: dict) -> list[Case]:
    """Every preset, then the proposed design constrained each way, on scenario ``fl``."""
    return [Case(p, p, [], fl) for p in PRESETS] + [
        Case(f"proposed {lab}", "proposed", sets, fl) for lab, sets in CONSTRAINED
    ]


def _step_experiments(step: dict) -> list[Experiment]:
    """Fig. 3 (the corrections) and Fig. 4 (the weights)."""
    corr = [
        Case(lab, "conventional", FIG3_EPS + [f"controller.correction='{c}'"], step)
        for lab, c in (
            ("none", "none"),
            ("[28] current", "current"),
            ("[29] weighted", "weighted"),
            ("integral", "integral"),
        )
    ]
    return [
        Experiment(
            "fig3",
            "Fig. 3 / Table 3: prediction corrections, objective (3) (q = 1)",
            STEP_METRICS,
            corr,
        ),
        Experiment(
            "fig4",
            "Fig. 4 / Table 4: weights q(j) and eps(j)",
            STEP_METRICS,
            _with_constrained(step),
        ),
    ]


def _rocking_experiments() -> list[Experiment]:
    """Figs. 5-7: rocking at a set-point of 0."""
    exps = []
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
                _with_constrained(fl),
            )
        )
    return exps


def _inertia(step: dict) -> Experiment:
    """Fig. 8: the load inertia changed, the model and the parameters not."""
    return Experiment(
        "fig8",
        "Fig. 8 / Table 5: load inertia J_L x factor, model and parameters unchanged",
        ("settling_time_2pct_ms", "rise_time_ms", "overshoot_pct", "code_peak", "saturations"),
        [
            Case(f"{p} J x{f:g}", p, [f"plant.inertia_factor={f}"], step)
            for p in PRESETS
            for f in INERTIAS
        ]
        + [
            Case(f"proposed {lab} J x{f:g}", "proposed", [*sets, f"plant.inertia_factor={f}"], step)
            for lab, sets in CONSTRAINED
            for f in INERTIAS
        ],
    )


def _hardware() -> list[Experiment]:
    """Figs. 9 and 10: the hardware's square wave and rocking, noise and dead band on."""
    sq = {"scenario.name": "square", "scenario.duration_s": 8.0}
    rk = {"scenario.name": "rocking", "scenario.duration_s": 6.0}
    return [
        Experiment(
            "fig9",
            "Fig. 9 (hardware): square wave +-5 deg/s, 4 s period, gyro noise and dead band on",
            STEP_METRICS,
            [Case(p, p, list(HARDWARE), sq) for p in PRESETS],
        ),
        Experiment(
            "fig10",
            "Fig. 10 (hardware): rocking 2 deg at 1 Hz, gyro noise and dead band on",
            ("rate_amplitude_dps", "rate_rms_dps", "jitter_rms_mil"),
            [Case(p, p, list(HARDWARE), rk) for p in PRESETS],
        ),
    ]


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
