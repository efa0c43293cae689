"""The controller a loop runs, as one named bundle, and the call the ISR makes.

:class:`Controller` carries every implementation's arrays so that one compiled loop runs
any: ``kind`` picks :data:`FLOAT` (the float64 reference, :mod:`gpcemu_firmware.gpc_step_f64`),
:data:`FIXED` (the integer firmware, :mod:`gpcemu_firmware.gpc_step`, fed rates quantised to its
rate format), :data:`FLOAT32` (the single-precision FPU firmware,
:mod:`gpcemu_firmware.gpc_step_f32`, fed the rates rounded to single) or :data:`OPEN_LOOP` (no
controller: the set-point array holds the codes). The host builds it in one place
(``gpcemu.core.build.controller``).

>>> c = Controller(FIXED, np.zeros(L.ST_SIZE), np.zeros(L.PRM_SIZE),
...                np.zeros(L.ST_SIZE, np.int32), np.zeros(L.PRM_SIZE, np.int32), 17,
...                *no_qp(), *no_f32())
>>> c.kind == FIXED, int(to_rate_word(1.0, 2.0**17))
(True, 131072)
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np
from llvmlite import ir
from numba import types
from numba.extending import intrinsic

from gpcemu_emulator.names import FIXED, FLOAT, FLOAT32
from gpcemu_firmware import layout as L
from gpcemu_firmware.gpc_step import gpc_qp_step, gpc_step
from gpcemu_firmware.gpc_step_f32 import gpc_qp_step_f32, gpc_step_f32
from gpcemu_firmware.gpc_step_f64 import gpc_qp_step_f64, gpc_step_f64
from gpcemu_firmware.jit import inline, kernel


class Controller(NamedTuple):
    """Everything a loop needs to run the controller."""

    kind: int  # FLOAT, FIXED, FLOAT32 or OPEN_LOOP
    fst: np.ndarray  # float64[ST_SIZE]: the reference's state
    fprm: np.ndarray  # float64[PRM_SIZE]: the reference's parameters
    qst: np.ndarray  # int32[ST_SIZE]: the firmware's state
    qprm: np.ndarray  # int32[PRM_SIZE]: the firmware's parameters
    rate_frac: int  # QY, the fraction length of the firmware's rate words
    # the constrained problem's arrays (gpcemu_firmware.qp_layout), empty for the clamp step
    fqs: np.ndarray  # float64[QS_SIZE]: the reference's problem state
    fqp: np.ndarray  # float64[QP_PRM_SIZE]: the reference's problem parameters
    qqs: np.ndarray  # int32[QS_SIZE]: the firmware's
    qqp: np.ndarray  # int32[QP_PRM_SIZE]
    # the single-precision firmware's arrays, empty for the others
    sst: np.ndarray  # float32[ST_SIZE]
    sprm: np.ndarray  # float32[PRM_SIZE]
    sqs: np.ndarray  # float32[QS_SIZE]: its problem state (empty for its clamp step)
    sqp: np.ndarray  # float32[QP_PRM_SIZE]


def no_qp() -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The constrained problem's four arrays of a clamp controller: empty."""
    return np.zeros(0), np.zeros(0), np.zeros(0, np.int32), np.zeros(0, np.int32)


def no_f32() -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The single-precision firmware's four arrays of another controller: empty."""
    return tuple(np.zeros(0, np.float32) for _ in range(4))  # type: ignore[return-value]


@kernel("int32(float64, float64)")
def to_rate_word(x_dps, scale):
    """A rate as the firmware's QY word: ``round(x * 2^QY)``, halves up, saturated."""
    v = np.floor(x_dps * scale + 0.5)
    return np.int32(min(max(v, -2147483648.0), 2147483647.0))


@inline()
def control(
    kind,
    fst,
    fprm,
    qst,
    qprm,
    rate_frac,
    fqs,
    fqp,
    qqs,
    qqp,
    sst,
    sprm,
    sqs,
    sqp,
    y_dps,
    sp_dps,
    sil,
    n,
):
    """Controller call ``n`` on the fields of a :class:`Controller`: ``(code, one-step
    prediction deg/s, correction deg/s)``. A loop unpacks the bundle once before it
    starts: a field read from the tuple inside the loop costs a reference count.

    ``sil`` is None, or (FIXED and FLOAT32) the tuple of :func:`sil_step`: the C step then
    computes the code, the Numba step beside it. Both steps are inlined (a call would
    take a reference count of each array per period)."""
    if kind == FLOAT:
        if fqp.size > 0:
            code = gpc_qp_step_f64(fst, fprm, fqs, fqp, y_dps, sp_dps)
        else:
            code = gpc_step_f64(fst, fprm, y_dps, sp_dps)
        return code, fst[L.ST_PRED], fst[L.ST_CORR]
    if kind == FIXED:
        scale = float(1 << rate_frac)
        yq, sq = to_rate_word(y_dps, scale), to_rate_word(sp_dps, scale)
        if qqp.size > 0:
            code = int(gpc_qp_step(qst, qprm, qqs, qqp, yq, sq))
        else:
            code = int(gpc_step(qst, qprm, yq, sq))
        if sil is not None:
            code = sil_step(sil, yq, sq, code, qst, qqs, n)
        return float(code), qst[L.ST_PRED] / scale, qst[L.ST_CORR] / scale
    if kind == FLOAT32:
        y32, sp32 = np.float32(y_dps), np.float32(sp_dps)
        if sqp.size > 0:
            code = int(gpc_qp_step_f32(sst, sprm, sqs, sqp, y32, sp32))
        else:
            code = int(gpc_step_f32(sst, sprm, y32, sp32))
        if sil is not None:
            code = sil_step_f32(sil, y32, sp32, code, sst, sqs, n)
        return float(code), float(sst[L.ST_PRED]), float(sst[L.ST_CORR])
    return sp_dps, 0.0, 0.0


@kernel()
def sil_step(sil, yq, sq, numba_code, qst, qqs, n):
    """Software in the loop: the C step on the same inputs as the Numba step; counts a
    mismatch of the code or of any state word; the C code is the one the plant gets.

    ``sil`` is ``(c_step, c_state, state_map, mismatches)``: a ctypes function, the C
    state struct as int32 words, each word's index in the firmware layout (-1:
    padding; from ``ST_SIZE`` on, in the constrained step's state ``qqs``), and
    ``[count, first period]``."""
    c_step, cst, cmap, mism = sil
    c = int(c_step(cst.ctypes.data, yq, sq))
    same = c == numba_code
    for i in range(cmap.size):
        k = cmap[i]
        if k >= L.ST_SIZE:
            if cst[i] != qqs[k - L.ST_SIZE]:
                same = False
        elif k >= 0 and cst[i] != qst[k]:
            same = False
    _tally_mismatch(mism, same, n)
    return c


@inline()
def _tally_mismatch(mism, same, n):
    """Count period ``n`` in ``mism`` (``[count, first period]``) unless ``same``."""
    if not same:
        mism[0] += 1
        if mism[1] < 0:
            mism[1] = n


@intrinsic
def _f32_bits(typingctx, x):
    """The IEEE bit pattern of a float32, as an int32 (a bit cast: no conversion)."""
    if x != types.float32:
        return None

    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.IntType(32))

    return types.int32(types.float32), codegen


f32_bits: Any = _f32_bits  # called as f32_bits(x) in compiled code


@kernel()
def sil_step_f32(sil, y32, sp32, numba_code, sst, sqs, n):
    """:func:`sil_step` for the single-precision firmware: the C step (``gpc_step_bits``
    of ``templates/f32/gpc_sil.c``) takes the rates' bit patterns; each float state word
    (from ``ST_SIZE`` on, the constrained step's ``sqs``) is compared bit for bit, the
    saturation count by value."""
    c_step, cst, cmap, mism = sil
    c = int(c_step(cst.ctypes.data, f32_bits(y32), f32_bits(sp32)))
    same = c == numba_code
    for i in range(cmap.size):
        k = cmap[i]
        if k >= L.ST_SIZE:
            if cst[i] != f32_bits(sqs[k - L.ST_SIZE]):
                same = False
        elif k == L.ST_SAT:
            if cst[i] != np.int32(sst[k]):
                same = False
        elif k >= 0 and cst[i] != f32_bits(sst[k]):
            same = False
    _tally_mismatch(mism, same, n)
    return c
