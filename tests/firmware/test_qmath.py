"""Each Q-format primitive against its one-line definition in Python ints."""

from __future__ import annotations

from hypothesis import given, settings
from hypothesis import strategies as st

from gpcemu_firmware import qmath as qm

I32 = st.one_of(
    st.integers(-(2**31), 2**31 - 1),
    st.sampled_from([-(2**31), -(2**31) + 1, -1, 0, 1, 2**31 - 2, 2**31 - 1]),
)
Q = st.integers(0, 31)
I64 = st.integers(-(2**62), 2**62)


def wrap32(x):
    return (x + 2**31) % 2**32 - 2**31


def sat32(x):
    return max(-(2**31), min(2**31 - 1, x))


@settings(max_examples=300, deadline=None)
@given(I32, I32, Q)
def test_multiplies(a, b, q):
    assert qm.mpy(a, b, q) == wrap32((a * b) // 2**q)
    half = 2**q // 2
    assert qm.rmpy(a, b, q) == wrap32((a * b + half) // 2**q)
    assert qm.rsmpy(a, b, q) == sat32((a * b + half) // 2**q)


@settings(max_examples=300, deadline=None)
@given(I32, I32)
def test_saturating_add_sub_and_clamp(a, b):
    assert qm.add_sat(a, b) == sat32(a + b)
    assert qm.sub_sat(a, b) == sat32(a - b)
    lo, hi = min(a, b), max(a, b)
    assert qm.sat(a // 3, hi, lo) == min(max(a // 3, lo), hi)
    assert qm.wrap32(a + b) == wrap32(a + b)
    assert qm.sat32(a * 4) == sat32(a * 4)


@settings(max_examples=300, deadline=None)
@given(I32, Q)
def test_iqint_truncates_toward_zero(a, q):
    expect = abs(a) // 2**q * (1 if a >= 0 else -1)
    assert qm.iqint(a, q) == expect


@settings(max_examples=300, deadline=None)
@given(I64, st.integers(0, 62))
def test_round_shift_is_round_half_up(x, s):
    import math
    from fractions import Fraction

    expect = math.floor(Fraction(x, 2**s) + Fraction(1, 2))
    assert qm.rshift_round(x, s) == expect
    if abs(x) < 2**31:
        assert qm.round_to_int(x, s) == expect


@settings(max_examples=300, deadline=None)
@given(I32, st.integers(0, 31), st.integers(0, 31))
def test_to_q(a, qf, qt):
    if qt >= qf:
        assert qm.to_q(a, qf, qt) == sat32(a * 2 ** (qt - qf))
    else:
        assert qm.to_q(a, qf, qt) == (a + 2 ** (qf - qt - 1)) // 2 ** (qf - qt)


@given(I32, I32, st.integers(-(2**62), 2**62 - 1))
def test_mac(a, b, acc):
    """In the range the quantiser proves for every accumulator (|acc| < 2^62)."""
    assert qm.mac(acc, a, b) == acc + a * b
