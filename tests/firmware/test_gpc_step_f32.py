"""The single-precision firmware against its plain numpy float32 model
(tests/golden_f32_model.py), bit for bit, and the C28x FPU's subnormal flush observed."""

from __future__ import annotations

import numpy as np
import pytest

from gpcemu.core import model
from gpcemu.core.config import resolve
from gpcemu.core.design.pack import params_f32
from gpcemu.core.plan import plan
from gpcemu.core.simulate import simulate
from gpcemu_emulator.ideal_plant import zoh_matrices
from gpcemu_firmware import layout as L
from gpcemu_firmware.gpc_step_f32 import gpc_step_f32, new_state_f32
from gpcemu_testing.golden_f32_model import F32, GoldenF32Gpc

CASES = [
    ("proposed", []),
    ("conventional", []),
    ("eps1.7", []),
    ("conventional", ["controller.correction='current'"]),
    ("proposed", ["controller.p=16"]),
    ("proposed", ["controller.p=1"]),
    ("proposed", ["model.discretization='zoh'"]),
]


def bits(x) -> np.ndarray:
    return np.asarray(x, dtype=np.float32).view(np.uint32)


def run_both(prm, inputs, flush=None):
    """The Numba step and the model over ``inputs``; the first call whose code or state
    differ (-1: none)."""
    st = new_state_f32()
    model = GoldenF32Gpc(prm) if flush is None else GoldenF32Gpc(prm, flush)
    for n, (y, sp) in enumerate(inputs):
        code = gpc_step_f32(st, prm, F32(y), F32(sp))
        ref = model.step(F32(y), F32(sp))
        if bits(code) != bits(ref) or not np.array_equal(bits(st), bits(model.st)):
            return n
    return -1


@pytest.mark.parametrize("preset,sets", CASES, ids=str)
def test_the_step_is_its_float32_model(preset, sets):
    """Random rates, clamps and large errors included."""
    prm = params_f32(model.reference_params(resolve(preset, overrides=sets)))
    rng = np.random.default_rng(2)
    inputs = [
        (
            float(rng.normal(0, 50 if n % 100 < 50 else 0.5)) * (30 if n % 97 == 0 else 1),
            float(rng.choice([0.0, 5.0, -300.0, 2000.0])),
        )
        for n in range(400)
    ]
    assert run_both(prm, inputs) == -1


TINY_INPUTS = [(1e-37 * (1 + n % 3), 0.0) for n in range(40)]
"""Rates a little above the smallest normal single: the products with the small
constants (g1 about 6.5e-6) fall below it, into the subnormals."""


def test_subnormal_results_are_flushed_to_zero():
    prm = params_f32(model.reference_params(resolve("proposed")))
    assert run_both(prm, TINY_INPUTS) == -1
    # the flush is observed: a model that keeps subnormals parts from the firmware
    assert run_both(prm, TINY_INPUTS, flush=F32) >= 0
    st = new_state_f32()
    for y, sp in TINY_INPUTS:
        gpc_step_f32(st, prm, F32(y), F32(sp))
    finite = st[np.isfinite(st)]
    assert finite.size == st.size
    small = np.abs(finite[finite != 0])
    assert small.size == 0 or small.min() >= F32(2.0**-126)  # nothing subnormal is kept


def test_a_subnormal_input_reads_as_zero():
    prm = params_f32(model.reference_params(resolve("proposed")))
    a, b = new_state_f32(), new_state_f32()
    gpc_step_f32(a, prm, F32(1e-40), F32(-1e-41))
    gpc_step_f32(b, prm, F32(0.0), F32(0.0))
    assert np.array_equal(bits(a), bits(b))


def test_the_code_rounds_to_nearest_even():
    """F32TOI16R: halves go to the even code (the Q-format step rounds them up)."""
    prm = params_f32(model.reference_params(resolve("proposed")))
    for u, code in ((2.5, 2.0), (3.5, 4.0), (-2.5, -2.0), (-0.4, 0.0)):
        st = new_state_f32()
        st[L.ST_U] = F32(u)
        # a zero step: no increment, the code is u's
        prm0 = prm.copy()
        prm0[L.PRM_K : L.PRM_K + L.P_MAX] = 0.0
        prm0[L.PRM_KC] = 0.0
        assert gpc_step_f32(st, prm0, F32(0.0), F32(0.0)) == code, u


@pytest.mark.parametrize("preset", ["proposed", "conventional"])
def test_the_closed_loop_runs_the_float32_model(preset):
    """``simulate`` on the ideal plant: every code is the model's, run against the same
    plant (the rates rounded to single as the loop rounds them)."""
    cfg = resolve(
        preset,
        flags={"sim.controller": "float32", "sim.plant": "ideal", "scenario.duration_s": 0.15},
    )
    run = simulate(cfg)
    ad, bd = zoh_matrices(*model.plant_tf(cfg), cfg.sim.ts_s)
    gold, x = GoldenF32Gpc(params_f32(model.reference_params(cfg))), np.zeros(2)
    for n in range(run.t_s.size):
        code = gold.step(F32(x[0]), F32(run.rate_ref_dps[n]))
        assert run.code[n] == code, n
        x = ad @ x + bd * float(code)


@pytest.mark.parametrize("scenario", ["step", "rocking"])
def test_single_precision_is_near_the_reference(scenario):
    """On the ideal plant the float32 firmware's codes stay within a code of the float64
    reference's. (On the emulated hardware the loops part further: the PWM's and the
    gyro's quantisation turn a code's difference into a different trajectory.)"""
    flags = {"scenario.name": scenario, "sim.plant": "ideal"}
    runs = {
        c: simulate(resolve("proposed", flags={**flags, "sim.controller": c}))
        for c in ("float", "float32")
    }
    assert np.abs(runs["float32"].code - runs["float"].code).max() <= 1.0


QP_CASES = [
    ("proposed", ["controller.constraints='qp'", "controller.envelope='step'"]),
    ("proposed", ["controller.constraints='qp'"]),
    (
        "proposed",
        [
            "controller.constraints='qp'",
            "controller.p=3",
            "controller.rate_limit_dps=20",
            "controller.qp_iterations=12",
        ],
    ),
    ("conventional", ["controller.constraints='qp'", "controller.envelope='step'"]),
]


@pytest.mark.parametrize("preset,sets", QP_CASES, ids=str)
def test_the_constrained_step_is_its_float32_model(preset, sets):
    """The constrained step in single precision against tests/golden_f32_qp_model.py:
    the code, the clamp step's state and the multipliers, bit for bit, over set-point
    steps of both signs (the envelope on either side), large errors and the clamps."""
    from gpcemu_firmware import qp_layout as Q
    from gpcemu_firmware.gpc_step_f32 import gpc_qp_step_f32
    from gpcemu_testing.golden_f32_qp_model import GoldenF32QpGpc

    cfg = resolve(preset, overrides=[*sets, "sim.controller=float32"])
    c = plan(cfg).controller()
    prm, qp = c.prm, c.qp
    gold = GoldenF32QpGpc(prm, qp)
    st, qs = new_state_f32(), np.zeros(Q.QS_SIZE, np.float32)
    p = int(prm[L.PRM_P])
    rng = np.random.default_rng(5)
    y = 0.0
    for n in range(240):
        sp = [5.0, -20.0, 0.0, 300.0][(n // 60) % 4]
        y = 0.8 * y + 0.2 * sp + float(rng.normal(0, 0.3))
        code = gpc_qp_step_f32(st, prm, qs, qp, F32(y), F32(sp))
        ref = gold.step(F32(y), F32(sp))
        assert bits(code) == bits(ref), n
        assert np.array_equal(bits(st), bits(gold.st)), n
        mult = [qs[Q.QS_Y + g * L.P_MAX + i] for g in range(Q.GROUPS) for i in range(p)]
        assert np.array_equal(bits(mult), bits([v for g in gold.y for v in g])), n
