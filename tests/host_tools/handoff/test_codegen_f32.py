"""The single-precision C handoff: its rules, its exact constants, the bundle's own test
on the host, the flush the vectors depend on, and SIL bit-exactness in the closed loop;
each check with a planted fault that must be caught."""

from __future__ import annotations

import re
import shutil
import subprocess
from functools import cache

import numpy as np
import pytest

from gpcemu.core.config import resolve
from gpcemu.core.design import fpu_cost
from gpcemu.core.plan import plan
from gpcemu.handoff import cbuild, sil
from gpcemu.handoff.arithmetic import CDesign
from gpcemu.handoff.codegen import generate
from gpcemu.handoff.cycles import budget_f32
from gpcemu.handoff.params_header import hex_float
from gpcemu.handoff.replay import states_from_reset
from gpcemu.handoff.silrun import run_sil
from gpcemu.handoff.vectors import (
    TINY,
    f32_words,
    limit_inputs_f32,
    state_digests_f32,
)
from gpcemu_firmware import layout as L
from gpcemu_firmware import qp_layout as Q
from gpcemu_testing import run_cli
from gpcemu_testing.c_text import preprocessed

DESIGNS = {
    "proposed": ("proposed", []),
    "conventional": ("conventional", []),
    "p1": ("proposed", ["controller.p=1"]),
    "p16": ("proposed", ["controller.p=16"]),
    "current": ("proposed", ["controller.correction='current'"]),
    "none": ("proposed", ["controller.correction='none'"]),
}
needs_gcc = pytest.mark.skipif(shutil.which("gcc") is None, reason="gcc not installed")


@cache
def cfg_of(name):
    preset, sets = DESIGNS[name]
    return resolve(preset, overrides=[*sets, "sim.controller=float32"])


@cache
def prm_of(name) -> np.ndarray:
    return plan(cfg_of(name)).controller().prm


@cache
def c_step(name, extra=()):
    return cbuild.build(CDesign.single(prm_of(name)), extra=extra)


def code_only(text: str) -> str:
    """C text without its comments."""
    return re.sub(r"/\*.*?\*/", "", text, flags=re.S)


@pytest.mark.parametrize("name", list(DESIGNS))
def test_every_constant_is_the_emulators_single_exactly(name):
    prm = prm_of(name)
    params = code_only(generate(CDesign.single(prm))["gpc_params.h"])
    lits = [
        float.fromhex(x) * (-1 if neg else 1)
        for neg, x in re.findall(r"(\(-)?(0x[0-9a-f.]+p[+-]\d+)f", params)
    ]
    p, na1, nb = (int(prm[k]) for k in (L.PRM_P, L.PRM_NA1, L.PRM_NB))
    want = [
        float(prm[k])
        for k in (
            L.PRM_ALPHA,
            L.PRM_OMA,
            L.PRM_KC,
            L.PRM_C1,
            L.PRM_G1,
            L.PRM_DU_MAX,
            L.PRM_U_MAX,
            L.PRM_E_MAX,
            L.PRM_RATE_MAX,
        )
    ]
    want += prm[L.PRM_K : L.PRM_K + p].tolist()
    for j in range(p):
        want += prm[L.PRM_F + j * L.NA1_MAX : L.PRM_F + j * L.NA1_MAX + na1].tolist()
    for j in range(p):
        want += prm[L.PRM_H + j * L.NB_MAX : L.PRM_H + j * L.NB_MAX + nb].tolist()
    assert lits == want


def test_hex_float_refuses_a_value_that_is_not_a_single():
    with pytest.raises(ValueError):
        hex_float(0.1)
    assert float.fromhex(hex_float(np.float32(2.0**-126))[:-1]) == 2.0**-126


@pytest.mark.parametrize("constrained", [False, True])
def test_the_c_is_float_only_without_division_or_library(constrained):
    """On the C the single-precision bundle compiles (``gpc_ctrl.c`` preprocessed with its
    headers: the one text holds the Q-format solver too, for the other arithmetic)."""
    prm = prm_of("proposed")
    qp_cfg = resolve("proposed", overrides=["sim.controller=float32", "controller.constraints=qp"])
    qp = plan(qp_cfg).controller().qp if constrained else None
    files = generate(CDesign.single(prm, qp))
    for name in ("gpc_ctrl.c", "gpc_arith.h", "gpc_ctrl.h", "gpc_params.h"):
        assert not re.search(r"#include\s*<(math|tgmath|fenv)\.h>", files[name]), name
    compiled = {"gpc_ctrl.c": preprocessed(files), "gpc_params.h": files["gpc_params.h"]}
    for name, text in compiled.items():
        text = code_only(text)
        assert not re.search(r"\bint64_t\b", text), name  # no wide integer arithmetic
        assert not re.search(r"\bdouble\b", text), name
        assert "/" not in text, name  # no division (and no line comment)
        assert not re.search(r"#include\s*<(math|tgmath|fenv)\.h>", text), name
        # every floating literal is a single: hexadecimal with the f suffix, or 0.0f
        for lit in re.findall(r"(?<![\w.])(?:0x[0-9a-f.]+p[+-]?\d+f?|\d+\.\d*f?)", text):
            assert lit.endswith("f"), (name, lit)


@needs_gcc
def test_the_bundle_passes_its_own_test_with_the_strict_float_flags(tmp_path):
    out = tmp_path / "b32"
    r = run_cli("codegen", "--controller", "float32", "--out", str(out))
    assert r.returncode == 0, r.stderr
    assert "(9660 vectors)" in r.stdout
    m = subprocess.run(["make", "-C", str(out), "test"], capture_output=True, text=True)
    assert m.returncode == 0, m.stdout + m.stderr
    assert "-Wdouble-promotion -Wfloat-conversion -ffp-contract=off" in m.stdout
    assert "PASS: 9660 vectors (codes and states)" in m.stdout
    # the same bundle built for an FPU that flushes, on the host (which does not): the
    # vectors' subnormal results are kept, and the tiny segments' states differ
    subprocess.run(["make", "-C", str(out), "clean"], check=True, capture_output=True)
    flags = "-std=c99 -O2 -Wall -Wextra -Werror -pedantic -ffp-contract=off -DGPC_FPU_FTZ"
    bad = subprocess.run(
        ["make", "-C", str(out), f"CFLAGS={flags}", "test"], capture_output=True, text=True
    )
    assert bad.returncode != 0 and "FAIL at vector" in bad.stdout


def test_the_digest_reads_negative_zero_as_zero_and_nothing_else():
    st = np.zeros((3, L.ST_SIZE), np.float32)
    st[1, L.ST_U] = -0.0
    st[2, L.ST_U] = 2.0**-149  # a subnormal: its own pattern (a flushed state has none)
    prm = prm_of("proposed")
    d = state_digests_f32(st, prm)
    assert d[0] == d[1] and d[2] != d[0]
    assert f32_words(np.array([-0.0, 1.0], np.float32)).tolist() == [0, 0x3F800000]


def test_the_limit_inputs_are_finite_and_reach_every_kind():
    meas, ref = limit_inputs_f32(3000, 1000.0, seed=7)
    for v in (meas, ref):
        assert v.dtype == np.float32 and np.all(np.isfinite(v))
        a = np.abs(v.astype(np.float64))
        assert np.any(a > 1e38) and np.any((a > 0) & (a < TINY)) and np.any(a > 1000.0)
        assert np.any((a >= TINY) & (a < 64 * TINY)) and np.any(np.signbit(v) & (v == 0))


@needs_gcc
@pytest.mark.parametrize("name", list(DESIGNS))
def test_sil_open_loop_at_the_limits(name):
    meas, ref = limit_inputs_f32(2000, 1000.0, seed=3)
    first, bad = sil.open_loop(c_step(name), CDesign.single(prm_of(name)), meas, ref)
    assert bad == 0, first


@needs_gcc
@pytest.mark.parametrize("plant", ["ideal", "emulated"])
def test_sil_closed_loop_and_a_constant_one_ulp_off_is_caught(plant):
    cfg = resolve(
        "proposed",
        flags={"sim.controller": "float32", "sim.plant": plant, "scenario.duration_s": 0.2},
    )
    loop = sil.closed_loop if plant == "ideal" else sil.emulated_closed_loop
    first, bad, codes = loop(c_step("proposed"), cfg)
    assert bad == 0 and codes.size == 200 and first == -1
    off = prm_of("proposed").copy()
    off[L.PRM_K + 2] = np.nextafter(off[L.PRM_K + 2], np.float32(np.inf))
    first, bad, _ = loop(cbuild.build(CDesign.single(off)), cfg)
    assert bad > 0 and first >= 0


@needs_gcc
def test_gpcemu_sil_float32_and_its_refusal_of_float():
    res = run_sil(2100, "float32")
    assert res["mismatches"] == 0 and res["controller"] == "float32"
    assert res["presets"] == ["conventional", "eps1.7", "proposed", "proposed-qp"]
    r = run_cli("sil", "--controller", "float", "--steps", "1000")
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "float32" in r.stderr


def test_the_vectors_are_the_float32_firmware_from_reset():
    """The states the digests cover are the Numba step's (checked by replaying one)."""
    prm = prm_of("proposed")
    meas = np.array([1.0, 2.5, -3.0], np.float32)
    code, states = states_from_reset(prm, None, meas, np.full(3, 10.0, np.float32))
    from gpcemu_firmware.gpc_step_f32 import gpc_step_f32, new_state_f32

    st = new_state_f32()
    for i in range(3):
        assert gpc_step_f32(st, prm, meas[i], np.float32(10.0)) == code[i]
    assert np.array_equal(st.view(np.uint32), states[-1].view(np.uint32))


@needs_gcc
@pytest.mark.parametrize("name", ["proposed", "p1", "p16", "none"])
def test_the_fpu_counts_are_the_c_built_for_the_c28x(name):
    """The instrumented C (GPC_FPU_FTZ, as the C28x builds it) counts what
    :func:`fpu_cost.step_op_counts_f32` states, the same on every call."""
    prm = prm_of(name)
    meas, ref = limit_inputs_f32(50, 1000.0, seed=11)
    row = budget_f32(prm, meas, ref)
    shape = (int(prm[L.PRM_P]), int(prm[L.PRM_NA1]), int(prm[L.PRM_NB]))
    assert row["counts"] == fpu_cost.step_op_counts_f32(*shape)
    assert row["counts"]["flush"] == 2  # only the inputs: the FPU flushes the results
    model = fpu_cost.FpuCostModel()
    assert row["cycles"] == model.step_cycles(row["counts"]) + model.isr_cycles()
    assert all(c.source for c in {**model.ops, **model.isr}.values())


QP_DESIGN = ["controller.constraints='qp'", "controller.envelope='step'"]


@needs_gcc
def test_the_constrained_step_in_c_closed_loop_and_a_multiplier_constant_off_is_caught():
    """The single-precision constrained C in the closed loop against gpc_qp_step_f32, the
    multipliers compared too; a momentum constant one ulp off in the C (planted) is seen."""
    cfg = resolve(
        "proposed",
        overrides=[*QP_DESIGN, "sim.controller=float32"],
        flags={"scenario.duration_s": 0.2},
    )
    ctrl = plan(cfg).controller()
    cs = cbuild.build(CDesign.single(ctrl.prm, ctrl.qp))
    assert cs.qp_p == 6 and cs.state_map().size == 3 + 2 + 6 + 2 + 18
    _, bad, codes = sil.emulated_closed_loop(cs, cfg)
    assert bad == 0 and codes.size == 200
    meas, ref = limit_inputs_f32(1500, 1000.0, seed=4)
    assert sil.open_loop(cs, CDesign.single(ctrl.prm, ctrl.qp), meas, ref)[1] == 0
    off = ctrl.qp.copy()
    off[Q.QP_BETA + 5] = np.nextafter(off[Q.QP_BETA + 5], np.float32(1.0))
    _, bad, _ = sil.emulated_closed_loop(cbuild.build(CDesign.single(ctrl.prm, off)), cfg)
    assert bad > 0


@needs_gcc
def test_the_constrained_bundle_passes_its_own_test(tmp_path):
    out = tmp_path / "b32qp"
    args = ["--set", "controller.constraints=qp", "--set", "controller.envelope=step"]
    r = run_cli("codegen", "--controller", "float32", *args, "--out", str(out))
    assert r.returncode == 0, r.stderr
    params = (out / "gpc_params.h").read_text()
    assert "#define GPC_QP 1" in params and "gpc_k[" not in params  # no clamp gain row
    m = subprocess.run(["make", "-C", str(out), "test"], capture_output=True, text=True)
    assert m.returncode == 0 and "PASS: 9660 vectors" in m.stdout, m.stdout + m.stderr
