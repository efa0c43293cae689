"""Software in the loop: the generated C, compiled by gcc, against the Numba firmware.

The C step runs in the closed loop in place of the Numba step (on the ideal plant or on
the emulated hardware, the same compiled loops ``simulate`` runs, given a ``sil``
tuple); the Numba step runs beside it on the same inputs, and every code and every
state word is compared (MathWorks' SIL criterion for fixed-point code: tolerance 0).
"""

from __future__ import annotations

from functools import cache

import numpy as np

from gpcemu.core import build
from gpcemu.core.config import Config
from gpcemu.core.model import plant_tf
from gpcemu.core.plan import plan
from gpcemu.handoff.arithmetic import CDesign
from gpcemu.handoff.cbuild import CStep
from gpcemu.handoff.replay import states_from_reset
from gpcemu_emulator.hardware import run as run_hw
from gpcemu_emulator.ideal_loop import IdealTraces, run_ideal
from gpcemu_emulator.ideal_plant import zoh_matrices
from gpcemu_firmware import layout as L
from gpcemu_firmware import qp_layout as Q
from gpcemu_firmware.gpc_step import qp_step_body, step_body
from gpcemu_firmware.jit import kernel
from gpcemu_firmware.qp_solve_float import qp_step_shaped_float


def _mismatches() -> np.ndarray:
    return np.array([0, -1], dtype=np.int64)  # [count, first period]


def closed_loop(cs: CStep, cfg: Config) -> tuple[int, int, np.ndarray]:
    """Run the C step in the ideal-plant loop of ``cfg`` (fixed controller);
    ``(first mismatching period, mismatches, codes)``."""
    ad, bd = zoh_matrices(*plant_tf(cfg), cfg.sim.ts_s)
    _, sp, base = build.scenario_signals(cfg)
    mism = _mismatches()
    out = IdealTraces.empty(sp.size)
    run_ideal(plan(cfg).controller(), ad, bd, sp, base, out, cs.sil_tuple(mism))
    return int(mism[1]), int(mism[0]), out.code


def emulated_closed_loop(cs: CStep, cfg: Config) -> tuple[int, int, np.ndarray]:
    """Run the C step in the emulated hardware loop (PWM, motor, gyro) of ``cfg``;
    ``(first mismatching period, mismatches, codes)``."""
    p = plan(cfg)
    hw = p.hardware
    _, sp, _ = build.scenario_signals(cfg)
    mism = _mismatches()
    hr = run_hw(
        hw,
        p.controller(),
        sp,
        build.carrier_base_dps(cfg, hw, sp.size),
        sil=cs.sil_tuple(mism),
    )
    return int(mism[1]), int(mism[0]), hr.traces.code


@cache
def shaped_run(p: int, na1: int, nb: int, mode: int):
    """The clamp step over arrays (as :func:`gpcemu.handoff.replay.replay`) with the step
    of one shape inlined (shape as compile-time constants,
    :func:`gpcemu_firmware.gpc_step.shaped_step`): what a loop that knows its shape runs,
    the fair partner of the generated C, whose shape is compiled in too."""
    P, NA1, NB, MODE = p, na1, nb, mode

    @kernel()
    def run(qst, qprm, meas, ref, code, pred):
        for i in range(meas.size):
            code[i] = step_body(qst, qprm, meas[i], ref[i], P, NA1, NB, MODE)
            pred[i] = qst[L.ST_PRED]

    return run


def design_qp_run(prm: np.ndarray, qp_prm: np.ndarray):
    """The constrained step compiled for one design, in the arithmetic of its arrays
    (int32: Q format; float32: the FPU's): its parameters frozen into the code as
    constants, as the generated C has them (``gpc_params.h``); the benchmark's fair
    partner of the C. Cached on disk per design (Numba keys a closure's cache entry by
    the values it holds: the design's arrays)."""
    PRM, QPRM = prm.copy(), qp_prm.copy()
    P, NA1, NB, MODE = (int(prm[k]) for k in (L.PRM_P, L.PRM_NA1, L.PRM_NB, L.PRM_MODE))
    N = int(qp_prm[Q.QP_N])
    FIXED = prm.dtype == np.int32

    @kernel()
    def run(qst, qs, meas, ref, code, pred):
        for i in range(meas.size):
            if FIXED:
                c = qp_step_body(qst, PRM, qs, QPRM, meas[i], ref[i], P, NA1, NB, MODE, N)
            else:
                c = qp_step_shaped_float(qst, PRM, qs, QPRM, meas[i], ref[i], P, NA1, NB, MODE, N)
            code[i] = np.int32(c)
            pred[i] = qst[L.ST_PRED]

    return run


def open_loop(cs: CStep, d: CDesign, meas: np.ndarray, ref: np.ndarray) -> tuple[int, int]:
    """Both steps of the design ``d`` over the same input words from reset; ``(first
    mismatching call, mismatches)``: calls whose code or prediction differ (as words: a
    float by its bits), plus one if the final states do (every word by its bits, the sign
    of a zero included; a single-precision saturation count by value)."""
    meas = np.ascontiguousarray(meas, d.prm.dtype)
    ref = np.ascontiguousarray(ref, d.prm.dtype)
    cst = cs.new_state()
    code_c, pred_c = cs.run(cst, meas.view(np.int32), ref.view(np.int32))
    code_n, states = states_from_reset(d.prm, d.qp, meas, ref)
    pred_n = states[:, L.ST_PRED].view(np.int32)
    diff = np.nonzero((code_c != code_n) | (pred_c != pred_n))[0]
    m = cs.state_map()
    final = states[-1] if meas.size else np.zeros(states.shape[1], states.dtype)
    bits = final.view(np.int32)
    single = d.arithmetic.single
    want = [int(final[k]) if single and k == L.ST_SAT else int(bits[k]) for k in m if k >= 0]
    bad = int(diff.size) + int(np.any(cst[m >= 0] != np.array(want)))
    return (int(diff[0]) if diff.size else -1), bad
