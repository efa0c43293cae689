"""The controller's arithmetic, one set of primitives per number type: the step is
written once over these names (:mod:`gpcemu_firmware.gpc_core`) and compiled per type.

Each primitive is a Numba overload picked by the type of its first argument: on int64
words (the Q-format firmware: int32 storage, int64 products, shifts carried in ``prm``,
narrowings saturated and counted, :mod:`gpcemu_firmware.qmath`), on float64 (the reference:
plain IEEE double, shifts ignored) or on float32 (the C28x FPU: IEEE single, round to
nearest even, no fused multiply-add, subnormal results flushed to +0). One line each:

====================  ==========================  ===================  =====================
primitive             int64 (Q format)            float64              float32 (C28x FPU)
====================  ==========================  ===================  =====================
``word(x, like)``     ``int64(x)``                ``float64(x)``       ``float32(x)``
``entry(x, like)``    ``int64(x)``                ``float64(x)``       ``ftz(float32(x))``
``mul(a, b)``         ``a * b``                   ``a * b``            ``ftz(a * b)``
``add(a, b)``         ``a + b``                   ``a + b``            ``ftz(a + b)``
``sub(a, b)``         ``a - b``                   ``a - b``            ``ftz(a - b)``
``shr(x, s)``         ``rshift_round(x, s)``      ``x``                ``x``
``narrow(x, n)``      ``narrow32(x, n)``          ``(x, n)``           ``(x, n)``
``code(u, s)``        ``round_to_int(u, s)``      ``floor(u + 0.5)``   ``rne(u)``
====================  ==========================  ===================  =====================

``sat(a, hi, lo)`` is ``min(max(a, lo), hi)`` in every type (a compare and a select:
exact). The float32 flush, ``ftz(x) = +0 if |x| < 2^-126 else x``, is what the C28x
FPU does to every result and every operand. Here it is applied where a subnormal can
arise: to every result, and to the two rates entering the step (``entry``, as the C's
``gpc_flush``). Every other word the step reads needs none: a state word is a flushed
result, a parameter was flushed when packed (``gpcemu.core.design.pack.params_f32``), a
constant is 0. (Flushing each parameter again at each read, as ``word`` once did, made
the float32 step 1.4 times its C.)
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numba import types
from numba.extending import overload

from gpcemu_firmware.qmath import narrow32, round_to_int, rshift_round, sat

__all__ = [
    "add",
    "code",
    "entry",
    "first_sum",
    "ftz",
    "join",
    "mac",
    "mul",
    "narrow",
    "sat",
    "shr",
    "sub",
    "tally",
    "word",
]

F32_TINY = np.float32(2.0**-126)  # the smallest normal single
F32_RNE = np.float32(1.5 * 2.0**23)  # adding and removing it rounds |x| < 2^22 to an integer


def _int(t) -> bool:
    return isinstance(t, types.Integer)


def _f64(t) -> bool:
    return t == types.float64


def _f32(t) -> bool:
    return t == types.float32


def ftz(x) -> Any:
    """``+0 if |x| < 2^-126 else x``: a subnormal single flushed, as the C28x FPU does."""
    return np.float32(0.0) if abs(x) < F32_TINY else x


def word(x, like) -> Any:
    """``x`` as a working value of the arithmetic of the array ``like`` (a conversion:
    ``x`` is a word of that arithmetic already, or a constant)."""


def entry(x, like) -> Any:
    """An input from outside the step (a measured rate, a set-point) as a working value
    of the arithmetic of ``like``: on float32 a subnormal flushed to +0."""


def mul(a, b) -> Any:
    """``a * b`` in the arithmetic of ``a``."""


def add(a, b) -> Any:
    """``a + b`` in the arithmetic of ``a``."""


def sub(a, b) -> Any:
    """``a - b`` in the arithmetic of ``a``."""


def mac(acc, a, b) -> Any:
    """``add(acc, mul(a, b))``."""


def shr(x, s) -> Any:
    """A product back to its value's format: :func:`gpcemu_firmware.qmath.rshift_round` on
    integers, nothing on floats (``s`` is 0 there)."""


def narrow(x, n) -> Any:
    """A value stored in 32 bits: :func:`gpcemu_firmware.qmath.narrow32` on integers (counted
    in ``n``), nothing on floats."""


def code(u, s) -> Any:
    """The code written to the FPGA from ``u``: the nearest integer, halves up on
    integers (``round_to_int``) and float64 (``floor(u + 0.5)``); to nearest even on
    float32 (the FPU's F32TOI16R; ``|u| < 2^15``)."""


def first_sum(acc) -> Any:
    """What the free response's second sum starts from: 0 on integers (its products
    have their own format), the first sum on floats (one running sum)."""


def join(first, second, s1, s2) -> Any:
    """The free response from its two sums: each shifted to QY and added on integers;
    the running sum (``second``) on floats."""


def tally(st, k, n) -> Any:
    """``st[k] += n`` for a count kept in the state: integers, float64 (as a float),
    float32 (exact below 2^24)."""


@overload(ftz, inline="always")
def _ftz(x):
    if _f32(x):
        return lambda x: np.float32(0.0) if abs(x) < F32_TINY else x
    return None


@overload(word, inline="always")
def _word(x, like):
    dt = like.dtype
    if _int(dt):
        return lambda x, like: np.int64(x)
    if _f64(dt):
        return lambda x, like: np.float64(x)
    if _f32(dt):
        return lambda x, like: np.float32(x)
    return None


@overload(entry, inline="always")
def _entry(x, like):
    if _f32(like.dtype):
        return lambda x, like: ftz(np.float32(x))
    return lambda x, like: word(x, like)


def _binary(op_int, op_f32):
    def impl(a, b):
        if _int(a) or _f64(a):
            return op_int
        if _f32(a):
            return op_f32
        return None

    return impl


overload(mul, inline="always")(_binary(lambda a, b: a * b, lambda a, b: ftz(a * b)))
overload(add, inline="always")(_binary(lambda a, b: a + b, lambda a, b: ftz(a + b)))
overload(sub, inline="always")(_binary(lambda a, b: a - b, lambda a, b: ftz(a - b)))


@overload(mac, inline="always")
def _mac(acc, a, b):
    return lambda acc, a, b: add(acc, mul(a, b))


@overload(shr, inline="always")
def _shr(x, s):
    if _int(x):
        return lambda x, s: rshift_round(x, s)
    return lambda x, s: x


@overload(narrow, inline="always")
def _narrow(x, n):
    if _int(x):
        return lambda x, n: narrow32(x, n)
    return lambda x, n: (x, n)


@overload(code, inline="always")
def _code(u, s):
    if _int(u):
        return lambda u, s: np.int32(round_to_int(u, s))
    if _f64(u):
        return lambda u, s: np.floor(u + 0.5)
    if _f32(u):
        return lambda u, s: (u + F32_RNE) - F32_RNE
    return None


@overload(first_sum, inline="always")
def _first_sum(acc):
    if _int(acc):
        return lambda acc: np.int64(0)
    return lambda acc: acc


@overload(join, inline="always")
def _join(first, second, s1, s2):
    if _int(first):
        return lambda first, second, s1, s2: rshift_round(first, s1) + rshift_round(second, s2)
    return lambda first, second, s1, s2: second


@overload(tally, inline="always")
def _tally(st, k, n):
    dt = st.dtype
    if _int(dt):

        def tally_int(st, k, n):
            st[k] += n

        return tally_int
    if _f64(dt):

        def tally_f64(st, k, n):
            st[k] += np.float64(n)

        return tally_f64
    if _f32(dt):

        def tally_f32(st, k, n):
            st[k] = st[k] + np.float32(n)

        return tally_f32
    return None
