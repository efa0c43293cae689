"""Software in the loop: the generated C, compiled by gcc, against the Numba firmware.

The C step runs in the closed loop in place of the Numba step (on the ideal plant or on
the emulated hardware, the same compiled loops ``simulate`` runs, given a ``sil``
tuple); the Numba step runs beside it on the same inputs, and every code and every
state word is compared (MathWorks' SIL criterion for fixed-point code: tolerance 0).
"""

from __future__ import annotations

from functools import cache

import numpy as np
from numba import njit

from emulator.hardware import run as run_hw
from emulator.ideal_loop import IdealTraces, run_ideal
from emulator.ideal_plant import zoh_matrices
from firmware import layout as L
from firmware.gpc_step import gpc_step, step_body
from host_tools import build
from host_tools.config import Config
from host_tools.design.model import plant_tf
from host_tools.design.quantize import Quantized
from host_tools.handoff.cbuild import CStep, c_state_as_layout


def _mismatches() -> np.ndarray:
    return np.array([0, -1], dtype=np.int64)  # [count, first period]


def closed_loop(cs: CStep, cfg: Config) -> tuple[int, int, np.ndarray]:
    """Run the C step in the ideal-plant loop of ``cfg`` (fixed controller);
    ``(first mismatching period, mismatches, codes)``."""
    ad, bd = zoh_matrices(*plant_tf(cfg), cfg.sim.ts_s)
    _, sp, base = build.scenario_signals(cfg)
    mism = _mismatches()
    out = IdealTraces.empty(sp.size)
    run_ideal(build.controller(cfg), ad, bd, sp, base, out, cs.sil_tuple(mism))
    return int(mism[1]), int(mism[0]), out.code


def emulated_closed_loop(cs: CStep, cfg: Config) -> tuple[int, int, np.ndarray]:
    """Run the C step in the emulated hardware loop (PWM, motor, gyro) of ``cfg``;
    ``(first mismatching period, mismatches, codes)``."""
    hw = build.hardware(cfg)
    _, sp, _ = build.scenario_signals(cfg)
    mism = _mismatches()
    hr = run_hw(
        hw,
        build.controller(cfg),
        sp,
        build.carrier_base_dps(cfg, hw, sp.size),
        sil=cs.sil_tuple(mism),
    )
    return int(mism[1]), int(mism[0]), hr.traces.code


@njit(cache=True, nogil=True)
def numba_run(qst, qprm, meas, ref, code, pred):
    """The Numba step over arrays (the reference side of the open-loop comparison)."""
    for i in range(meas.size):
        code[i] = gpc_step(qst, qprm, meas[i], ref[i])
        pred[i] = qst[L.ST_PRED]


@cache
def shaped_run(p: int, na1: int, nb: int, mode: int):
    """:func:`numba_run` with the step of one shape inlined (shape as compile-time
    constants, :func:`firmware.gpc_step.shaped_step`): what a loop that knows its shape
    runs, the fair partner of the generated C, whose shape is compiled in too."""
    P, NA1, NB, MODE = p, na1, nb, mode

    @njit(cache=True, nogil=True)
    def run(qst, qprm, meas, ref, code, pred):
        for i in range(meas.size):
            code[i] = step_body(qst, qprm, meas[i], ref[i], P, NA1, NB, MODE)
            pred[i] = qst[L.ST_PRED]

    return run


@njit(cache=True, nogil=True)
def run_with_states(qst, qprm, meas, ref, code, states):
    """The Numba step over arrays, keeping the state after every call."""
    for i in range(meas.size):
        code[i] = gpc_step(qst, qprm, meas[i], ref[i])
        states[i, :] = qst


def open_loop(cs: CStep, qz: Quantized, meas: np.ndarray, ref: np.ndarray) -> tuple[int, int]:
    """Both steps over the same input words from reset; ``(first mismatching call,
    mismatches)``: calls whose code or prediction differ, plus one if the final states do."""
    cst = cs.new_state()
    code_c, pred_c = cs.run(cst, meas, ref)
    qst = np.zeros(L.ST_SIZE, dtype=np.int32)
    code_n, pred_n = np.zeros(meas.size, np.int32), np.zeros(meas.size, np.int32)
    numba_run(qst, qz.prm, meas, ref, code_n, pred_n)
    diff = np.nonzero((code_c != code_n) | (pred_c != pred_n))[0]
    bad = int(diff.size) + int(np.any(c_state_as_layout(cst, cs.na1, cs.nb) != qst))
    return (int(diff[0]) if diff.size else -1), bad
