"""The FPGA PWM block: the exact code -> duty map, and when a new code takes effect."""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gpcemu.core.config import resolve
from gpcemu_emulator.pwm import PwmSetupError, duty, pwm_setup
from gpcemu_testing.open_loop import hw_for, open_loop


def test_duty_is_exact_for_every_code():
    p = pwm_setup(100e6, 20e3, 60.0, 0.00375)
    r = Fraction(p.num, p.den)
    assert r == Fraction(p.tbprd) * Fraction("0.00375") / (2 * 60)
    for code in range(-12000, 12001):
        c = p.cmpa(code)
        ideal = Fraction(p.tbprd, 2) - code * r  # the compare value as a rational
        assert c == math.floor(ideal + Fraction(1, 2))
        # bridge (bipolar) average voltage (2 d - 1) V_bus, within half a tick of the code's
        v = (2 * duty(c, p.tbprd) - 1) * 60
        assert abs(v - code * Fraction("0.00375")) <= Fraction(60, p.tbprd)


@pytest.mark.parametrize(
    "clock,carrier,ok",
    [
        (100e6, 20e3, True),
        (100e6, 30e3, False),
        (100e6, 12.5e3, False),
        (100.02e6, 20e3, False),
        (60e6, 10e3, True),
    ],
)
def test_carrier_must_be_whole_even_ticks_and_whole_per_control(clock, carrier, ok):
    if ok:
        p = pwm_setup(clock, carrier, 60.0, 0.00375)
        assert p.period_ticks == clock / carrier
    else:
        with pytest.raises(PwmSetupError, match=r"pwm\.carrier_hz"):
            pwm_setup(clock, carrier, 60.0, 0.00375)


@pytest.mark.parametrize(
    "load,latency_us,first_new",
    [
        ("zero", 30.0, 201),  # written at 10.030 ms, mid-period: next zero at 10.050
        ("zero", 20.0, 201),
        ("zero_period", 30.0, 201),  # after the period instant (10.025): still the next zero
        ("zero_period", 10.0, 200.5),  # before it: the down-ramp of the same period
    ],
)
def test_a_code_written_mid_period_appears_at_the_next_load(load, latency_us, first_new):
    cfg = resolve()
    hw = hw_for(cfg, load=load, latency_s=latency_us * 1e-6)
    codes = [0] * 10 + [4000] * 5  # the new code at ISR 10 (10 ms)
    tr = open_loop(hw, codes, window=(198, 204))
    w = tr.window
    old_c = hw.pwm.cmpa(0)
    new_c = hw.pwm.cmpa(4000)
    tb = hw.pwm.tbprd
    # the instants where leg A falls (counting down): 2 TBPRD - CMPA into each period
    t_ticks = np.round(w[:, 0] * hw.pwm.clock_hz).astype(int)
    volts = w[:, 1]
    falls = [t for t, v0, v1 in zip(t_ticks[1:], volts[:-1], volts[1:]) if v0 > 0 > v1]
    rises = [t for t, v0, v1 in zip(t_ticks[1:], volts[:-1], volts[1:]) if v0 < 0 < v1]
    per = 2 * tb
    assert len(rises) >= 5 and len(falls) >= 5  # six periods: the edges are there
    for t in rises:
        k = t // per
        assert t % per == (new_c if k >= np.ceil(first_new) else old_c), (t, k)
    for t in falls:
        k = t // per
        new = k + 0.5 >= first_new
        assert t % per == 2 * tb - (new_c if new else old_c), (t, k)


def test_unipolar_bridge_has_three_levels_and_the_same_average():
    cfg = resolve()
    for mod in ("bipolar", "unipolar"):
        hw = hw_for(cfg, modulation=mod)
        tr = open_loop(hw, [3000] * 3, window=(40, 41))
        w = tr.window
        t = np.r_[w[:, 0], 41 * hw.pwm.period_ticks / hw.pwm.clock_hz]
        avg = np.sum(w[:, 1] * np.diff(t)) / (t[-1] - t[0])
        c = hw.pwm.cmpa(3000)
        assert avg == pytest.approx(float((2 * duty(c, hw.pwm.tbprd) - 1) * 60), abs=1e-9)
        levels = set(np.unique(w[:, 1]).tolist())
        assert levels == ({-60.0, 60.0} if mod == "bipolar" else {0.0, 60.0})


def test_dead_band_costs_the_voltage_the_theory_says():
    """Bipolar, current positive: each period loses V_bus * 2 DB / (2 TBPRD) on average."""
    cfg = resolve()
    db = 100
    hw = hw_for(cfg, dead_band_ticks=db)
    tr = open_loop(hw, [6000] * 40, window=(700, 701))
    w = tr.window
    assert np.all(w[:, 2] > 0)  # the current stays positive
    t = np.r_[w[:, 0], 701 * hw.pwm.period_ticks / hw.pwm.clock_hz]
    avg = np.sum(w[:, 1] * np.diff(t)) / (t[-1] - t[0])
    c = hw.pwm.cmpa(6000)
    ideal = float((2 * duty(c, hw.pwm.tbprd) - 1) * 60)
    assert avg == pytest.approx(ideal - 60.0 * db / hw.pwm.tbprd, abs=1e-9)


def ideal_cmpa(code: int, p) -> int:
    """The rounded rational ideal, with Fractions: ``round_half_up(TB/2 - code r)``."""
    r = Fraction(p.num, p.den)
    code = min(max(code, -(2**15)), 2**15 - 1)
    return min(max(math.floor(Fraction(p.tbprd, 2) - code * r + Fraction(1, 2)), 0), p.tbprd)


CARRIERS = st.sampled_from(
    [
        (100e6, 20e3),
        (100e6, 1e3),
        (100e6, 100e3),
        (60e6, 10e3),
        (150e6, 25e3),
        (80e6, 16e3),
        (100e6, 8e3),
    ]
)


BUSES = st.one_of(
    st.sampled_from([60.0, 48.0, 24.0, 30.0, 12.0, 28.0, 100.0, 270.0]), st.floats(5.0, 400.0)
)
VOLTS_PER_CODE = st.one_of(
    st.sampled_from([0.00375, 0.0025, 0.005, 0.0125, 0.001, 0.0075]), st.floats(1e-5, 0.05)
)


@settings(max_examples=150, deadline=None)
@given(
    CARRIERS, BUSES, VOLTS_PER_CODE, st.lists(st.integers(-(2**20), 2**20), min_size=1, max_size=50)
)
def test_compare_map_against_fractions_on_random_configurations(carrier, bus_v, vpc, codes):
    """Exact maps (power-of-two denominators, drawn from realistic decimals) equal the
    rational ideal for every code; inexact ones are at most one tick from it and within
    the worst error they report."""
    try:
        p = pwm_setup(carrier[0], carrier[1], bus_v, vpc)
    except PwmSetupError:
        return  # refused with a reason: allowed
    m = p.map
    assert m.acc_bits <= 62
    for code in [*codes, -(2**15), 2**15 - 1, 0, 1, -1]:
        diff = abs(p.cmpa(code) - ideal_cmpa(code, p))
        assert diff == 0 if m.exact else diff <= m.worst_ticks <= 1


def test_inexact_map_reports_its_true_worst_error():
    p = pwm_setup(100e6, 20e3, 28.0, 0.00375)  # 75/448 tick per code
    assert not p.map.exact
    worst = max(abs(p.cmpa(c) - ideal_cmpa(c, p)) for c in range(-(2**15), 2**15))
    assert p.map.worst_ticks == worst
    assert p.map.worst_volts == pytest.approx(worst * 2 * 28.0 / p.tbprd)


def test_a_volts_per_code_one_ulp_off_runs_as_the_decimal_would():
    """Issue 10: the exact ratio had numerators near 1e17 and the int64 mapping wrapped
    (5461 % overshoot); the block's map has bounded widths."""
    from gpcemu.core.simulate import simulate

    near = simulate(
        resolve(
            overrides=["controller.volts_per_code=0.0037500000000000003"],
            flags={"sim.controller": "fixed"},
        )
    )
    ref = simulate(resolve(flags={"sim.controller": "fixed"}))
    assert near.metrics["overshoot_pct"] == pytest.approx(ref.metrics["overshoot_pct"], abs=0.05)
