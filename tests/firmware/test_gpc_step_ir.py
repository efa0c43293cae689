"""The compiled firmware step is integer-only and allocation-free: read from its LLVM IR."""

from __future__ import annotations

import re

import pytest
from numba import njit

from gpcemu_firmware.gpc_step import (
    QP_STEP_SIGNATURE,
    STEP_SIGNATURE,
    gpc_qp_step,
    gpc_step,
    shaped_step,
)
from gpcemu_firmware.gpc_step_f32 import (
    QP_STEP_SIGNATURE_F32,
    STEP_SIGNATURE_F32,
    gpc_qp_step_f32,
    gpc_step_f32,
)

FORBIDDEN_FLOAT = re.compile(
    r"\b(fadd|fsub|fmul|fdiv|frem|fneg|fcmp|fptosi|fptoui|sitofp|uitofp|"
    r"fpext|fptrunc|double|float|half)\b"
)
FORBIDDEN_ALLOC = re.compile(
    r"NRT_MemInfo_alloc\w*|NRT_incref|NRT_decref|NRT_Allocate\w*|"
    r"\bmalloc\b|\bcalloc\b|\brealloc\b|\bfree\b"
)


SHAPES = [(6, 3, 2, 2), (6, 3, 2, 0), (6, 3, 2, 1), (1, 3, 2, 2), (16, 3, 2, 2), (6, 3, 1, 2)]
"""The shapes of the presets and of the horizons and orders the bench and tests use."""


def function_ir(dispatcher, mangled_start: str, signature: str = STEP_SIGNATURE) -> str:
    """The IR of a step's own function (not the CPython wrapper Numba adds).

    The cached dispatcher cannot be inspected, so the same Python function is compiled
    once more with the same signature and options, without the cache."""
    fresh = njit(signature, nogil=True)(dispatcher.py_func)
    module = fresh.inspect_llvm(fresh.signatures[0])
    funcs = re.split(r"\n(?=define )", module)
    named = [
        (re.match(r"define [^@]*@([\w.$]+)", f).group(1), f)  # type: ignore[union-attr]
        for f in funcs
        if f.startswith("define")
    ]
    body = [f for name, f in named if name.startswith(mangled_start)]
    assert len(body) == 1, [name for name, _ in named]
    return body[0]


@pytest.fixture(scope="module", params=["generic", "constrained", *SHAPES], ids=str)
def step_ir(request) -> str:
    """The generic step's IR, the constrained step's, and each shaped step's."""
    if request.param == "generic":
        return function_ir(gpc_step, "_ZN15gpcemu_firmware8gpc_step8gpc_step")
    if request.param == "constrained":
        return function_ir(
            gpc_qp_step, "_ZN15gpcemu_firmware8gpc_step11gpc_qp_step", QP_STEP_SIGNATURE
        )
    ir = function_ir(shaped_step(*request.param), "_ZN15gpcemu_firmware8gpc_step11shaped_step")
    assert "gpc_step_shaped" in ir.split("\n")[0]
    return ir


def test_no_floating_point(step_ir):
    hits = sorted(set(FORBIDDEN_FLOAT.findall(step_ir)))
    assert hits == [], f"floating point in the firmware step: {hits}"


def test_no_allocation_or_refcount(step_ir):
    hits = sorted(set(FORBIDDEN_ALLOC.findall(step_ir)))
    assert hits == [], f"allocation or reference counting in the firmware step: {hits}"


def test_only_integer_intrinsics_are_called(step_ir):
    """Integer min / max / abs and masked vector memory access of integers (a load, a store,
    or, where the CPU has them, as on AVX-512, a gather or scatter through a vector of
    pointers): nothing that computes in floating point, nothing that calls out."""
    called = set(re.findall(r"call [^@]*@([\w.$]+)", step_ir))
    integer = (
        r"llvm\.(smin|smax|umin|umax|abs)\.(v\d+)?i\d+"
        r"|llvm\.masked\.(load|store|gather|scatter)\.v\d+i\d+\.(v\d+)?p0"
    )
    assert all(re.fullmatch(integer, c) for c in called), called


def test_the_checks_catch_a_float_and_an_allocation():
    """The same extraction on a step that uses a float and allocates fails both checks."""
    import numpy as np

    @njit("int32(int32[::1], int32[::1], int32, int32)")
    def bad(st, prm, a, b):
        tmp = np.zeros(3)
        tmp[0] = a * 0.5
        return np.int32(tmp[0])

    ir = bad.inspect_llvm(bad.signatures[0])
    assert FORBIDDEN_FLOAT.search(ir) and FORBIDDEN_ALLOC.search(ir)


# ---- the single-precision step: float32 only --------------------------------------

FORBIDDEN_DOUBLE = re.compile(
    r"\b(double|half|fp128|x86_fp80|fpext|fptrunc|fdiv|frem)\b|"  # wider types, division
    r"llvm\.(fma|fmuladd)\.|\b(contract|fast|reassoc|afn|arcp)\b"  # fusion, fast-math
)
SINGLE_INTRINSICS = r"llvm\.(fabs|minnum|maxnum)\.f32|llvm\.[su](min|max)\.i(32|64)"
"""The intrinsics a single-precision step may call: single-precision ones, and integer
min / max (a loop's trip count over the horizon)."""


@pytest.fixture(scope="module", params=["clamp", "constrained"])
def f32_ir(request) -> str:
    """The single-precision step's IR, and its constrained step's."""
    if request.param == "clamp":
        return function_ir(
            gpc_step_f32, "_ZN15gpcemu_firmware12gpc_step_f3212gpc_step_f32", STEP_SIGNATURE_F32
        )
    return function_ir(
        gpc_qp_step_f32,
        "_ZN15gpcemu_firmware12gpc_step_f3215gpc_qp_step_f32",
        QP_STEP_SIGNATURE_F32,
    )


def test_the_single_step_uses_single_precision_only(f32_ir):
    hit = FORBIDDEN_DOUBLE.search(f32_ir)
    assert hit is None, f"not single precision only: {hit.group(0) if hit else ''}"
    assert re.search(r"\bfmul float\b", f32_ir) and re.search(r"\bfadd float\b", f32_ir)


def test_the_single_step_allocates_nothing_and_calls_no_library(f32_ir):
    assert FORBIDDEN_ALLOC.findall(f32_ir) == []
    called = set(re.findall(r"call [^@]*@([\w.$]+)", f32_ir))
    assert all(re.fullmatch(SINGLE_INTRINSICS, c) for c in called), called


def test_a_float64_literal_or_a_fused_multiply_add_is_caught():
    """The same check on a float32 step that multiplies by a float64 literal, and on one
    compiled to let LLVM fuse a multiply and an add (the C28x has no FMA)."""

    @njit(STEP_SIGNATURE_F32)
    def wide(st, prm, a, b):
        return a * 0.1

    @njit(STEP_SIGNATURE_F32, fastmath={"contract"})
    def fused(st, prm, a, b):
        return a * b + prm[0]

    for bad in (wide, fused):
        assert FORBIDDEN_DOUBLE.search(bad.inspect_llvm(bad.signatures[0])), bad
