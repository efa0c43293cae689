"""The controller a loop runs, as one named bundle of one number type, and the call its
ISR makes.

A :class:`Controller` holds the arrays of one arithmetic: the step's state and parameters
(``int32`` words of the Q-format firmware, :mod:`gpcemu_firmware.gpc_step`; ``float32`` of
the FPU firmware, :mod:`gpcemu_firmware.gpc_step_f32`; ``float64`` of the reference,
:mod:`gpcemu_firmware.gpc_step_f64`), the constrained problem's two arrays or ``None`` for
the clamp step, and the Q-format rate words' fraction length. Their types pick the step:
:func:`isr` is resolved when a loop is compiled, so a loop compiles once per arithmetic and
law and loads only the firmware it runs. :data:`OPEN_LOOP` (every array ``None``) runs no
controller: the set-point array holds the codes. The host builds one in one place
(``gpcemu.core.build.controller``).

>>> c = Controller(np.zeros(L.ST_SIZE, np.int32), np.zeros(L.PRM_SIZE, np.int32), None, None, 17)
>>> arithmetic(c), arithmetic(OPEN_LOOP), int(to_rate_word(1.0, 2.0**17))
('fixed', None, 131072)
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np
from llvmlite import ir
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic

from gpcemu_firmware import layout as L
from gpcemu_firmware.jit import inline, kernel


class Controller(NamedTuple):
    """Everything a loop needs to run the controller, in one number type."""

    st: Any  # the step's state (gpcemu_firmware.layout): int32, float32 or float64 words
    prm: Any  # its parameters, the same type
    qs: Any  # the constrained problem's state (gpcemu_firmware.qp_layout); None: clamp step
    qp: Any  # the constrained problem's parameters; None: clamp step
    rate_frac: int  # QY, the fraction length of the Q-format rate words (0 in floating point)


OPEN_LOOP = Controller(None, None, None, None, 0)
"""No controller: a loop writes the set-point array's values as the codes."""

_ARITHMETICS = {np.dtype(np.int32): "fixed", np.dtype(np.float32): "float32"}


def arithmetic(ctrl: Controller) -> str | None:
    """The ``sim.controller`` name of ``ctrl``'s arithmetic (None: :data:`OPEN_LOOP`)."""
    if ctrl.st is None:
        return None
    return _ARITHMETICS.get(ctrl.st.dtype, "float")


@kernel("int32(float64, float64)")
def to_rate_word(x_dps, scale):
    """A rate as the firmware's QY word: ``round(x * 2^QY)``, halves up, saturated."""
    v = np.floor(x_dps * scale + 0.5)
    return np.int32(min(max(v, -2147483648.0), 2147483647.0))


@kernel()
def _q_words(rate_frac, y_dps, sp_dps):
    """The rates as Q-format words of ``rate_frac`` fraction bits."""
    scale = float(1 << rate_frac)
    return to_rate_word(y_dps, scale), to_rate_word(sp_dps, scale)


@kernel()
def _single_words(rate_frac, y_dps, sp_dps):
    """The rates rounded to single."""
    return np.float32(y_dps), np.float32(sp_dps)


@kernel()
def _float_words(rate_frac, y_dps, sp_dps):
    """The rates as they are (the float64 reference, the open loop)."""
    return y_dps, sp_dps


@kernel(error_model="numpy")  # divides by 2^QY, never zero: no error path to keep
def _q_readout(st, rate_frac):
    """The one-step prediction and the correction of a Q-format state, deg/s (exact:
    a quotient by a power of two)."""
    scale = float(1 << rate_frac)
    return st[L.ST_PRED] / scale, st[L.ST_CORR] / scale


@kernel()
def _float_readout(st, rate_frac):
    """The one-step prediction and the correction of a floating-point state, deg/s."""
    return float(st[L.ST_PRED]), float(st[L.ST_CORR])


@kernel()
def _no_readout(st, rate_frac):
    """The open loop predicts nothing (``st`` is None)."""
    return 0.0, 0.0


def _word(st) -> str:
    """The arithmetic of a state array's Numba type: "none", "int32", "float32", "float64"."""
    return "none" if isinstance(st, types.NoneType) else str(st.dtype)


def firmware_steps(word: str):
    """``(clamp step, constrained step)`` of the arithmetic whose state word is ``word``
    ("int32", "float32" or "float64"), imported when first asked for (a loop of that
    arithmetic compiling, a replay): a process loads only the firmware it runs."""
    if word == "int32":
        from gpcemu_firmware.gpc_step import gpc_qp_step, gpc_step

        return gpc_step, gpc_qp_step
    if word == "float32":
        from gpcemu_firmware.gpc_step_f32 import gpc_qp_step_f32, gpc_step_f32

        return gpc_step_f32, gpc_qp_step_f32
    from gpcemu_firmware.gpc_step_f64 import gpc_qp_step_f64, gpc_step_f64

    return gpc_step_f64, gpc_qp_step_f64


class _Direct:
    """A kernel called from generated code: typed for its arguments when the caller is
    typed, then called directly when it is lowered (no wrapper function in between)."""

    def __init__(self, typingctx, kernel, *argtys):
        self.callee = types.Dispatcher(kernel)
        self.sig = self.callee.get_call_type(typingctx, argtys, {})

    def __call__(self, context, builder, *llargs):
        return context.get_function(self.callee, self.sig)(builder, list(llargs))


class _Step:
    """The firmware step of ``st``'s arithmetic on rate words of types ``y_word``,
    ``sp_word``: the clamp step when ``qp`` is None, else the constrained one (None for
    the open loop: its code is the set-point word)."""

    def __init__(self, typingctx, st, prm, qs, qp, y_word, sp_word):
        self.clamp = isinstance(qp, types.NoneType)
        self.direct = None
        self.return_type = sp_word
        if not isinstance(st, types.NoneType):
            clamp_step, qp_step = firmware_steps(_word(st))
            self.direct = (
                _Direct(typingctx, clamp_step, st, prm, y_word, sp_word)
                if self.clamp
                else _Direct(typingctx, qp_step, st, prm, qs, qp, y_word, sp_word)
            )
            self.return_type = self.direct.sig.return_type

    def __call__(self, context, builder, st, prm, qs, qp, y_word, sp_word):
        if self.direct is None:
            return sp_word
        if self.clamp:
            return self.direct(context, builder, st, prm, y_word, sp_word)
        return self.direct(context, builder, st, prm, qs, qp, y_word, sp_word)


@intrinsic
def _isr(typingctx, st, prm, qs, qp, rate_frac, y_dps, sp_dps, sil, n):
    word = _word(st)
    words = _Direct(
        typingctx,
        {"int32": _q_words, "float32": _single_words}.get(word, _float_words),
        rate_frac,
        y_dps,
        sp_dps,
    )
    y_word, sp_word = words.sig.return_type
    step = _Step(typingctx, st, prm, qs, qp, y_word, sp_word)
    check = None
    if not isinstance(sil, types.NoneType):
        c_step = sil_step_f32 if word == "float32" else sil_step
        check = _Direct(typingctx, c_step, sil, y_word, sp_word, types.int64, st, qs, n)
    pick = {"none": _no_readout, "int32": _q_readout}.get(word, _float_readout)
    readout = _Direct(typingctx, pick, st, rate_frac)
    sig = types.UniTuple(types.float64, 3)(st, prm, qs, qp, rate_frac, y_dps, sp_dps, sil, n)

    def codegen(context, builder, signature, llargs):
        a_st, a_prm, a_qs, a_qp, a_frac, a_y, a_sp, a_sil, a_n = llargs
        y_w, sp_w = cgutils.unpack_tuple(builder, words(context, builder, a_frac, a_y, a_sp), 2)
        code = step(context, builder, a_st, a_prm, a_qs, a_qp, y_w, sp_w)
        code_ty = step.return_type
        if check is not None:
            whole = context.cast(builder, code, code_ty, types.int64)
            code = check(context, builder, a_sil, y_w, sp_w, whole, a_st, a_qs, a_n)
            code_ty = check.sig.return_type
        pred, corr = cgutils.unpack_tuple(builder, readout(context, builder, a_st, a_frac), 2)
        pred_ty, corr_ty = readout.sig.return_type
        out = (
            context.cast(builder, code, code_ty, types.float64),
            context.cast(builder, pred, pred_ty, types.float64),
            context.cast(builder, corr, corr_ty, types.float64),
        )
        return context.make_tuple(builder, signature.return_type, out)

    return sig, codegen


@intrinsic
def _firmware_step(typingctx, st, prm, qs, qp, y_word, sp_word):
    step = _Step(typingctx, st, prm, qs, qp, y_word, sp_word)
    sig = step.return_type(st, prm, qs, qp, y_word, sp_word)

    def codegen(context, builder, signature, llargs):
        return step(context, builder, *llargs)

    return sig, codegen


firmware_step: Any = _firmware_step
"""``firmware_step(st, prm, qs, qp, y_word, sp_word) -> code``, in compiled code: the
step of ``st``'s arithmetic (the constrained one when ``qp`` is an array) on rate words
as that firmware takes them, called directly (no wrapper: no reference count)."""


isr: Any = _isr
"""``isr(st, prm, qs, qp, rate_frac, y_dps, sp_dps, sil, n) -> (code, pred_dps, corr_dps)``,
in compiled code: controller call ``n`` on the fields of a :class:`Controller`, the code
as a float (an integer value). The arithmetic's rate words, its step (the constrained one
when ``qp`` is an array), the C step beside it when ``sil`` is the tuple of
:func:`sil_step` (Q format and float32: the C computes the code, the Numba step is
checked against it) and its readout are chosen by the arguments' types when the caller
is compiled, and called directly: a loop compiles once per arithmetic and law, loads only
the firmware it runs, and takes no reference count per call. A loop unpacks the bundle
once before it starts (a field read from the tuple inside the loop costs a reference
count)."""


@kernel()
def sil_step(sil, yq, sq, numba_code, st, qs, n):
    """Software in the loop: the C step on the same inputs as the Numba step; counts a
    mismatch of the code or of any state word; the C code is the one the plant gets.

    ``sil`` is ``(c_step, c_state, state_map, mismatches)``: a ctypes function, the C
    state struct as int32 words, each word's index in the firmware layout (-1:
    padding; from ``ST_SIZE`` on, in the constrained step's state ``qs``, None for a
    clamp step, whose map has none), and ``[count, first period]``."""
    c_step, cst, cmap, mism = sil
    c = int(c_step(cst.ctypes.data, yq, sq))
    same = c == numba_code
    for i in range(cmap.size):
        k = cmap[i]
        if k >= L.ST_SIZE:
            if qs is None or cst[i] != qs[k - L.ST_SIZE]:  # a clamp step's map has none
                same = False
        elif k >= 0 and cst[i] != st[k]:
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
def sil_step_f32(sil, y32, sp32, numba_code, st, qs, n):
    """:func:`sil_step` for the single-precision firmware: the C step (``gpc_step_words``
    of the bundle's ``gpc_sil.c``) takes the rates' bit patterns; each float state word
    (from ``ST_SIZE`` on, the constrained step's ``qs``) is compared bit for bit, the
    saturation count by value."""
    c_step, cst, cmap, mism = sil
    c = int(c_step(cst.ctypes.data, f32_bits(y32), f32_bits(sp32)))
    same = c == numba_code
    for i in range(cmap.size):
        k = cmap[i]
        if k >= L.ST_SIZE:
            if qs is None or cst[i] != f32_bits(qs[k - L.ST_SIZE]):
                same = False
        elif k == L.ST_SAT:
            if cst[i] != np.int32(st[k]):
                same = False
        elif k >= 0 and cst[i] != f32_bits(st[k]):
            same = False
    _tally_mismatch(mism, same, n)
    return c
