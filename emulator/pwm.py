"""The FPGA PWM block: code to compare value, triangle carrier, H-bridge legs.

An up-down counter clocked at ``clock_hz`` counts 0 .. TBPRD .. 0; one carrier
period is ``2 TBPRD`` ticks. A leg's gate is set when the counter meets the compare
value counting up and cleared when it meets it counting down (TI ePWM up-down mode,
CAU = set, CAD = clear), so it is high for ``2 (TBPRD - CMPA)`` ticks, duty
``(TBPRD - CMPA) / TBPRD``. The compare register is double-buffered: a code written
by the DSP goes to the shadow register and is loaded at the next counter zero (option:
at zero and at period), so a write lands one load later, never mid-ramp.

The code maps to the average bridge voltage ``code * volts_per_code``; with a bus
``V_bus`` the duty of leg A is ``1/2 + V / (2 V_bus)``, so the ideal compare value is
``TBPRD/2 - code r`` with ``r = TBPRD volts_per_code / (2 V_bus)`` ticks per code,
rounded half up. The block computes it as hardware does, in integer operations whose
widths :func:`compare_map` chooses and checks (:func:`cmpa_of`):

    CMPA = clamp((OFFSET - sat16(code) * GAIN) >>> SHIFT, 0, TBPRD)
    GAIN = r 2^SHIFT (rounded),  OFFSET = (TBPRD + 1) 2^(SHIFT - 1)

exact when ``r`` has a power-of-two denominator (the paper's system: 5/64 tick per
code, GAIN 5, SHIFT 6); otherwise the worst difference from the rounded ideal is
reported (:attr:`CompareMap.worst_ticks`).

>>> pwm = pwm_setup(100e6, 20e3, 60.0, 0.00375)
>>> pwm.tbprd, pwm.num, pwm.den, pwm.map.gain, pwm.map.shift, pwm.map.exact
(2500, 5, 64, 5, 6, True)
>>> [pwm.cmpa(c) for c in (-12000, 0, 1, 7, 12000)]
[2188, 1250, 1250, 1249, 313]
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from functools import lru_cache

from gpcemu_emulator.names import (
    BIPOLAR,
)
from gpcemu_firmware.jit import inline, kernel


class PwmSetupError(ValueError):
    """A PWM configuration the FPGA cannot realise (message names the key)."""


CODE_BITS = 16
"""The DSP writes a signed 16-bit code; the block saturates wider values to it."""
CODE_MIN, CODE_MAX = -(1 << (CODE_BITS - 1)), (1 << (CODE_BITS - 1)) - 1
GAIN_BITS_MAX = 31  # the multiplier's constant input (a DSP block takes 18-27 bits)
SHIFT_MAX = 40
APPROX_TICKS = Fraction(1, 256)
"""An inexact ratio is approximated until the gain error over the code range is at most
this many ticks."""
ACC_BITS_MAX = 62  # the 64-bit emulator and the HDL accumulator keep headroom


@dataclass(frozen=True)
class CompareMap:
    """The block's code-to-compare arithmetic and how far it is from the ideal."""

    gain: int  # ticks per code in Q(shift)
    shift: int
    offset: int  # (TBPRD + 1) 2^(shift - 1)
    exact: bool  # equal to the rounded rational ideal for every code
    acc_bits: int  # signed width of OFFSET - code * GAIN
    worst_ticks: int  # largest |CMPA - ideal CMPA| over the 16-bit codes (0 if exact)
    worst_volts: float  # the same in average bridge volts (2 V_bus / TBPRD per tick)


def _ideal_cmpa(code: int, tbprd: int, r: Fraction) -> int:
    """``round_half_up(TBPRD/2 - code r)`` clamped to 0..TBPRD, exactly."""
    c = (tbprd * r.denominator - 2 * code * r.numerator + r.denominator) // (2 * r.denominator)
    return min(max(c, 0), tbprd)


def compare_map(tbprd: int, r: Fraction, bus_v: float) -> CompareMap:
    """Choose GAIN and SHIFT for ``r`` ticks per code; refuse what does not fit."""
    den = r.denominator
    if den & (den - 1) == 0 and den.bit_length() - 1 <= SHIFT_MAX:
        shift = max(1, den.bit_length() - 1)
        gain = r.numerator << (shift - (den.bit_length() - 1))
        exact = True
    else:
        exact = False
        for shift in range(1, SHIFT_MAX + 1):
            gain = round(r * 2**shift)
            if abs(Fraction(gain, 2**shift) - r) * CODE_MAX <= APPROX_TICKS:
                break
        else:
            raise PwmSetupError(
                f"controller.volts_per_code: {float(r):.6g} compare ticks per "
                f"code cannot be approximated with a {SHIFT_MAX}-bit shift"
            )
    if gain.bit_length() > GAIN_BITS_MAX:
        raise PwmSetupError(
            f"controller.volts_per_code: {float(r):.6g} compare ticks per code "
            f"needs a {gain.bit_length()}-bit gain (allowed: at most "
            f"{GAIN_BITS_MAX} bits; lower the bus or the carrier period)"
        )
    offset = (tbprd + 1) << (shift - 1)
    acc = max(abs(offset) + (-CODE_MIN) * gain, 1)
    acc_bits = acc.bit_length() + 1
    if acc_bits > ACC_BITS_MAX:
        raise PwmSetupError(
            f"pwm: the compare arithmetic needs {acc_bits} bits (allowed: at most {ACC_BITS_MAX})"
        )
    worst = 0
    if not exact:
        worst = max(
            abs(int(cmpa_of(c, tbprd, gain, shift, offset)) - _ideal_cmpa(c, tbprd, r))
            for c in range(CODE_MIN, CODE_MAX + 1)
        )
    return CompareMap(gain, shift, offset, exact, acc_bits, worst, worst * 2.0 * bus_v / tbprd)


@dataclass(frozen=True)
class PwmSetup:
    """Integer description of the PWM block."""

    tbprd: int  # counter period register: carrier period = 2 * tbprd ticks
    num: int  # the ideal compare ticks per code = num / den (exact)
    den: int
    period_ticks: int  # 2 * tbprd
    periods_per_control: int
    clock_hz: float
    bus_v: float
    map: CompareMap  # how the block computes the compare value

    def cmpa(self, code: int) -> int:
        """The compare value the block loads for ``code``."""
        return int(cmpa_of(code, self.tbprd, self.map.gain, self.map.shift, self.map.offset))


def _exact(x: float) -> Fraction:
    """The decimal a user wrote (``0.00375``), not its binary neighbour."""
    return Fraction(repr(float(x)))


@lru_cache(maxsize=64)  # a pure function of numbers (a campaign asks again and again)
def pwm_setup(
    clock_hz: float,
    carrier_hz: float,
    bus_v: float,
    volts_per_code: float,
    control_hz: float = 1000.0,
) -> PwmSetup:
    """Check the carrier against the clock and the control rate; build the mapping."""
    ticks = _exact(clock_hz) / _exact(carrier_hz)
    if ticks.denominator != 1 or ticks % 2 != 0:
        raise PwmSetupError(
            f"pwm.carrier_hz = {carrier_hz:g}: a carrier period of {float(ticks):g} "
            f"clock ticks (allowed: an even whole number of ticks of "
            f"pwm.clock_hz = {clock_hz:g}, for an up-down counter)"
        )
    per_ctrl = _exact(carrier_hz) / _exact(control_hz)
    if per_ctrl.denominator != 1:
        raise PwmSetupError(
            f"pwm.carrier_hz = {carrier_hz:g}: {float(per_ctrl):g} carrier periods "
            f"per control period (allowed: a whole number, so that every "
            f"ISR starts at counter zero)"
        )
    tbprd = int(ticks) // 2
    r = tbprd * _exact(volts_per_code) / (2 * _exact(bus_v))
    return PwmSetup(
        tbprd,
        r.numerator,
        r.denominator,
        2 * tbprd,
        int(per_ctrl),
        float(clock_hz),
        float(bus_v),
        compare_map(tbprd, r, float(bus_v)),
    )


@kernel("int64(int64, int64, int64, int64, int64)")
def cmpa_of(code, tbprd, gain, shift, offset):
    """The block's compare value: ``clamp((offset - sat16(code) gain) >> shift, 0, tbprd)``
    (arithmetic shift; :func:`compare_map` bounds every intermediate below 2^62)."""
    c = (offset - min(max(code, CODE_MIN), CODE_MAX) * gain) >> shift
    return min(max(c, 0), tbprd)


LEG_LOW, LEG_HIGH, LEG_DEAD = 0, 1, 2
"""A bridge leg: its low switch on, its high switch on, or both off (dead time)."""


@inline()
def leg_state(tau, rise, fall, db):
    """State at tick ``tau`` of a leg whose gate is high on ``[rise, fall)`` of the period;
    each switch turns on ``db`` ticks after the other turns off."""
    if db == 0:
        return LEG_HIGH if rise <= tau < fall else LEG_LOW
    if rise + db <= tau < fall:
        return LEG_HIGH
    if rise <= tau < rise + db or fall <= tau < fall + db:
        return LEG_DEAD
    return LEG_LOW


@inline()
def leg_state_inverse(tau, rise, fall, db):
    """State of the complementary leg (bipolar): its gate high outside ``[rise, fall)``."""
    if db == 0:
        return LEG_LOW if rise <= tau < fall else LEG_HIGH
    if tau >= fall + db or tau < rise:
        return LEG_HIGH
    if rise <= tau < rise + db or fall <= tau < fall + db:
        return LEG_DEAD
    return LEG_LOW


@inline()
def legs(tau, cu, cd, tbprd, db, modulation):
    """``(state of leg A, state of leg B)`` at tick ``tau`` of a period whose up ramp
    compares with ``cu`` and down ramp with ``cd``."""
    ra, fa = cu, 2 * tbprd - cd
    sa = leg_state(tau, ra, fa, db)
    if modulation == BIPOLAR:
        return sa, leg_state_inverse(tau, ra, fa, db)
    return sa, leg_state(tau, tbprd - cu, tbprd + cd, db)


def duty(cmpa: int, tbprd: int) -> Fraction:
    """Duty of a leg, exactly: ``(TBPRD - CMPA) / TBPRD``."""
    return Fraction(tbprd - cmpa, tbprd)
