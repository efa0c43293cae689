"""The constrained step's iteration count N, chosen once per design on its design run.

``controller.qp_iterations``, or (0) the smallest N whose a posteriori certificate keeps
every predicted rate within ``controller.qp_rate_tol_dps`` of the optimal plan's in every
period of the design run (:func:`design_run`): a stage of the plan
(:mod:`gpcemu.core.plan`), kept per design run (a sweep over the hardware, the gyro or
the faults chooses N once).

>>> from gpcemu.core.config import resolve
>>> qp = {"controller.constraints": "qp", "controller.envelope": "step"}
>>> iterations(resolve(preset="proposed", flags=qp))
12
"""

from __future__ import annotations

import json
import math

from gpcemu.core.config import with_values
from gpcemu.core.design.qp_check import IdealRun, replay_ideal
from gpcemu.core.design.quantize import Quantized, QuantizeError, quantize
from gpcemu.core.design.quantize_qp import quantize_qp
from gpcemu.core.model import design, firmware_spec, plant_tf, qp_spec
from gpcemu.core.scenario import scenario_signals
from gpcemu.core.schema import Config
from gpcemu_emulator.ideal_plant import zoh_matrices
from gpcemu_firmware import qp_layout as Q


def iterations(cfg: Config, qz: Quantized | None = None) -> int:
    """The solver's iteration count N of ``cfg`` (``qz``: its clamp step's quantisation,
    if already made). N is the design's, not the scenario's or the plant's under test. A
    design no N up to ``N_MAX`` certifies is refused."""
    n = cfg.controller.qp_iterations
    if n > 0:
        return n
    run = design_run(cfg)
    key = json.dumps({k: run.to_dict()[k] for k in _REPLAY_SECTIONS}, sort_keys=True)
    if key not in _CHOSEN:
        _CHOSEN[key] = _choose(run, qz)
    return _CHOSEN[key]


_CHOSEN: dict[str, int] = {}
_REPLAY_SECTIONS = ("plant", "model", "controller", "scenario", "firmware", "sim")
"""What the design run reads: the hardware, the gyro and the faults do not enter the
ideal loop, so a sweep over them chooses N once."""


NO_FAULTS = {
    "faults.gyro": "none",
    **{f"faults.{k}_{e}_s": 0.0 for k in ("gyro", "overrun", "bus_sag") for e in ("start", "end")},
}
"""Every fault window empty."""


def design_run(cfg: Config) -> Config:
    """The run :func:`iterations` certifies N over: ``cfg``'s design, a step of
    ``scenario.step_dps`` over the step's default length, fixed point, the nominal ideal
    plant, no fault (the faults are the run's: a run with a fault window on the emulated
    hardware has the same design run as without)."""
    return with_values(
        cfg,
        {
            "plant.inertia_factor": 1.0,
            "sim.plant": "ideal",
            "sim.controller": "fixed",
            "scenario.name": "step",
            "scenario.duration_s": 0.0,
            **NO_FAULTS,
        },
    )


def _choose(run: Config, qz: Quantized | None) -> int:
    """The first N whose whole design run is within the tolerance: each N's replay stops
    at its first period beyond it. None is: the best N (the least worst bound, the
    smaller N on a tie) for the refusal, found exactly, each N's stopped replay a lower
    bound of its worst, the most promising replayed whole first."""
    tol = run.controller.qp_rate_tol_dps
    d, fw, qp = design(run), firmware_spec(run), qp_spec(run)
    qz = quantize(d, fw) if qz is None else qz
    ad, bd = zoh_matrices(*plant_tf(run), run.sim.ts_s)
    _, sp, base = scenario_signals(run)
    loop = IdealRun(ad, bd, sp, base)
    lower: dict[int, float] = {}
    for n in range(1, Q.N_MAX + 1):
        r = replay_ideal(loop, qz, quantize_qp(d, fw, qp, qz, n), stop_above_dps=tol)
        if not r["stopped"]:
            return n
        lower[n] = r["rate_dps"]
    best = (math.inf, 0)
    for n in sorted(lower, key=lambda k: (lower[k], k)):
        if (lower[n], n) >= best:
            break  # this N's worst is at least its lower bound: no better than the best
        worst = replay_ideal(loop, qz, quantize_qp(d, fw, qp, qz, n))["rate_dps"]
        best = min(best, (worst, n))
    raise QuantizeError(
        f"controller.qp_rate_tol_dps = {tol:g}: no iteration count up to {Q.N_MAX} certifies "
        f"it (the best, N = {best[1]}, certifies {best[0]:.3g} deg/s); allowed: a larger "
        "tolerance, or controller.qp_iterations set"
    )
