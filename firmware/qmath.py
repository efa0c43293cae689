"""Q-format primitives with the C28x / IQmath arithmetic, one per name.

A value in format Qn is the int32 ``round(x * 2^n)``; products and accumulators are
int64; ``>>`` is the arithmetic (floor) shift of the C28x. Each primitive states its
exact arithmetic in one line. They are Numba functions inlined into their callers;
every argument and result is an integer.

>>> mpy(3 << 20, -(1 << 19), 20), rmpy(3, 1, 1), rsmpy(1 << 30, 1 << 30, 28)
(-1572864, 2, 2147483647)
>>> add_sat(2**31 - 1, 1), sub_sat(-2**31, 1), sat(7, 5, -5), iqint(-5, 1)
(2147483647, -2147483648, 5, -2)
>>> narrow32(2**31, 0), narrow32(-2**31, 0), narrow32(-2**31 - 1, 4)
((2147483647, 1), (-2147483648, 0), (-2147483648, 5))
>>> rshift_round(5, 1), rshift_round(-5, 1), rshift_round(-6, 2), round_to_int(3 << 15, 16)
(3, -2, -1, 2)
"""

from __future__ import annotations

from gpcemu_firmware.jit import inline

INT32_MAX = 2**31 - 1
INT32_MIN = -(2**31)

_jit = inline()


@_jit
def wrap32(x):
    """``x mod 2^32`` as a signed int32 (what a 32-bit store keeps)."""
    return ((x + 2**31) & 0xFFFFFFFF) - 2**31


@_jit
def sat32(x):
    """``min(max(x, -2^31), 2^31 - 1)``: a saturating store to 32 bits."""
    return min(max(x, INT32_MIN), INT32_MAX)


@_jit
def narrow32(x, n):
    """``(sat32(x), n + (x outside int32))``: a saturating store that counts; the test is
    ``(x + 2^31) >> 32 != 0``, exact for every int64 (the add wraps)."""
    return sat32(x), n + (((x + 2**31) >> 32) != 0)


@_jit
def mpy(a, b, q):
    """``__IQmpy``: ``wrap32((int64(a) * int64(b)) >> q)`` (floor, no saturation)."""
    return wrap32((a * b) >> q)


@_jit
def rmpy(a, b, q):
    """``_IQrmpy``: ``wrap32((int64(a) * int64(b) + 2^(q-1)) >> q)`` (round half up)."""
    return wrap32((a * b + ((1 << q) >> 1)) >> q)


@_jit
def rsmpy(a, b, q):
    """``_IQrsmpy``: ``sat32((int64(a) * int64(b) + 2^(q-1)) >> q)`` (round, saturate)."""
    return sat32((a * b + ((1 << q) >> 1)) >> q)


@_jit
def add_sat(a, b):
    """``sat32(int64(a) + int64(b))``."""
    return sat32(a + b)


@_jit
def sub_sat(a, b):
    """``sat32(int64(a) - int64(b))``."""
    return sat32(a - b)


@_jit
def sat(a, hi, lo):
    """``_IQsat``: ``min(max(a, lo), hi)``."""
    return min(max(a, lo), hi)


@_jit
def iqint(a, q):
    """``_IQint``: the integer part of Qq ``a``, truncated toward zero."""
    return a >> q if a >= 0 else -((-a) >> q)


@_jit
def rshift_round(acc, s):
    """``(acc + 2^(s-1)) >> s`` on int64, round half up; ``acc`` itself for ``s = 0``."""
    return (acc + ((1 << s) >> 1)) >> s


@_jit
def round_to_int(a, q):
    """Qq ``a`` to the nearest integer, halves up: ``(a + 2^(q-1)) >> q``."""
    return (a + ((1 << q) >> 1)) >> q


@_jit
def mac(acc, a, b):
    """``acc + int64(a) * int64(b)``: one multiply-accumulate into 64 bits."""
    return acc + a * b


@_jit
def to_q(a, q_from, q_to):
    """Qq_from ``a`` in Qq_to: ``sat32(a * 2^(q_to - q_from))`` widening, else
    :func:`rshift_round` by ``q_from - q_to``."""
    if q_to >= q_from:
        return sat32(a * (1 << (q_to - q_from)))
    return rshift_round(a, q_from - q_to)
