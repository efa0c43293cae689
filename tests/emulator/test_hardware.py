"""The emulated hardware against analytic answers: motor, ripple, gyro, closed loop."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from scipy.linalg import expm
from scipy.signal import lti, step

from gpcemu.core import build, model
from gpcemu.core.build import hardware
from gpcemu.core.config import resolve, with_values
from gpcemu.core.simulate import simulate
from gpcemu_emulator.hw_plant import ANCHOR_TICKS, system, tick_tables
from gpcemu_emulator.motor import derive_motor
from gpcemu_emulator.pwm import duty
from gpcemu_testing.open_loop import open_loop

R2D = 180.0 / math.pi


def applied_volts(hw, code):
    c = hw.pwm.cmpa(code)
    return float((2 * duty(c, hw.pwm.tbprd) - 1) * hw.pwm.bus_v)


def test_derived_motor_reproduces_eq_23():
    cfg = resolve()
    m = build.motor(cfg)
    gain_rad_per_v, a2, a1 = m.transfer()
    assert gain_rad_per_v * cfg.controller.volts_per_code * R2D == pytest.approx(0.05358, rel=1e-12)
    assert (a2, a1) == (pytest.approx(0.001667, rel=1e-12), pytest.approx(0.7588, rel=1e-12))
    assert m.l_h / m.r_ohm == pytest.approx(0.001667 / 0.7588, rel=1e-12)  # T_e = 2.197 ms
    assert m.k_e == pytest.approx(4.010, abs=5e-4)  # docs/paper-notes.md


def test_tick_tables_are_the_matrix_exponential():
    cfg = resolve()
    a, b = system(build.motor(cfg), build.gyro(cfg))
    phi, gam = tick_tables(a, b, 1e-8, 5000)
    m = np.zeros((7, 7))
    m[:4, :4], m[:4, 4:] = a, b
    for n in (1, 7, 312, 2500, 4999):
        e = expm(m * 1e-8 * n)
        np.testing.assert_allclose(phi[n], e[:4, :4], rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(gam[n], e[:4, 4:], rtol=1e-9, atol=1e-15)


def _numpy_tick_tables(a, b, tick_s, n_max):
    """The obvious composition in numpy (the reference of the compiled one)."""
    m = np.zeros((7, 7))
    m[:4, :4], m[:4, 4:] = a, b
    e1 = expm(m * tick_s)
    phi = np.empty((n_max + 1, 4, 4))
    gam = np.empty((n_max + 1, 4, 3))
    phi[0], gam[0] = np.eye(4), 0.0
    for n in range(n_max):
        if n > 0 and n % ANCHOR_TICKS == 0:
            en = expm(m * tick_s * n)
            phi[n], gam[n] = en[:4, :4], en[:4, 4:]
        phi[n + 1] = e1[:4, :4] @ phi[n]
        gam[n + 1] = e1[:4, :4] @ gam[n] + e1[:4, 4:]
    return phi, gam


@pytest.mark.parametrize(
    "sets",
    [{}, {"plant.inertia_factor": 2.0}, {"gyro.bandwidth_hz": 0.0}, {"pwm.carrier_hz": 2000.0}],
)
def test_compiled_tick_tables_are_bit_for_bit_numpys(sets):
    cfg = with_values(resolve(), sets)
    hw = build.hardware(cfg)
    a, b = system(hw.motor, hw.gyro)
    args = (a, b, 1.0 / hw.pwm.clock_hz, hw.pwm.period_ticks)
    for got, want in zip(tick_tables(*args), _numpy_tick_tables(*args)):
        assert np.array_equal(got, want)


def test_constant_code_gives_the_plant_gain():
    """0.05358 deg/s per code in steady state, within 0.5 % (the duty's resolution
    costs 0.16 % at code 1000: 3.744 V applied for 3.75 V asked)."""
    hw = hardware(resolve())
    tr = open_loop(hw, [1000] * 8000)
    assert tr.plant_dps[-1] / 1000 == pytest.approx(0.05358, rel=5e-3)
    # and exactly the applied voltage's speed
    assert tr.plant_dps[-1] == pytest.approx(applied_volts(hw, 1000) / hw.motor.k_e * R2D, rel=1e-4)


def test_pwm_driven_step_matches_the_continuous_transfer_function():
    cfg = resolve()
    hw = hardware(cfg)
    n = 400
    tr = open_loop(hw, [1000] * n)
    v = applied_volts(hw, 1000)
    gain, a2, a1 = model.plant_tf(cfg)
    t_load = hw.pwm.period_ticks / hw.pwm.clock_hz  # first load after the write
    t = np.arange(n) * 1e-3
    on = t >= t_load
    _, y_on = step(lti([gain * v / 0.00375], [a2, a1, 1.0]), T=t[on] - t_load)
    y = np.zeros(n)
    y[on] = y_on
    final = gain * v / 0.00375
    err = np.abs(tr.plant_dps - y).max()
    assert err < 0.01 * final, err / final


def test_current_ripple_matches_the_rl_circuit():
    """Locked rotor (huge J), bipolar +-V_bus: the periodic RL ripple in closed form."""
    cfg = resolve()
    m0 = build.motor(cfg)
    hw = replace(hardware(cfg), motor=replace(m0, j_kgm2=1e9))
    for code in (0, 3000, -8000):
        tr = open_loop(hw, [code] * 30, window=(560, 580))
        i = tr.window[:, 2]
        c = hw.pwm.cmpa(code)
        tau = m0.l_h / m0.r_ohm
        tick = 1.0 / hw.pwm.clock_hz
        t_on, t_off = 2 * (hw.pwm.tbprd - c) * tick, 2 * c * tick
        tp = t_on + t_off
        ripple = (
            2
            * 60.0
            / m0.r_ohm
            * (1 - math.exp(-t_on / tau))
            * (1 - math.exp(-t_off / tau))
            / (1 - math.exp(-tp / tau))
        )
        assert i.max() - i.min() == pytest.approx(ripple, rel=0.02)


def test_fast_path_equals_segment_by_segment():
    """Recording the whole run forces every period through the segment path."""
    hw = hardware(resolve())
    codes = (3000 * np.sin(np.arange(120) / 7.0)).round()
    fast = open_loop(hw, codes)
    slow = open_loop(hw, codes, window=(0, 120 * hw.pwm.periods_per_control))
    for a, b in ((slow.plant_dps, fast.plant_dps), (slow.current_a, fast.current_a)):
        # the two paths compose the same tick tables in a different order: round-off only
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-8 * np.abs(b).max())


def test_coulomb_friction_lowers_the_steady_speed_by_theory():
    cfg = resolve(overrides=["motor.coulomb_nm=2.0"])
    hw = hardware(cfg)
    tr = open_loop(hw, [4000] * 6000)
    m = hw.motor
    w = applied_volts(hw, 4000) / m.k_e - 2.0 * m.r_ohm / (m.k_e * m.k_t)
    assert tr.plant_dps[-1] == pytest.approx(w * R2D, rel=2e-3)


def test_gyro_bias_noise_lsb_and_seed():
    base = ["gyro.arw_deg_rth=0.3", "gyro.bias_dps=0.01", "gyro.lsb_dps=0.0005"]
    hw = hardware(resolve(overrides=base))
    tr = open_loop(hw, [0] * 20000)
    sigma = 0.3 / 60 * math.sqrt(1000.0)
    assert tr.meas_dps.std() == pytest.approx(math.sqrt(sigma**2 + 0.0005**2 / 12), rel=0.03)
    assert tr.meas_dps.mean() == pytest.approx(0.01, abs=4 * sigma / math.sqrt(20000))
    q = tr.meas_dps / 0.0005
    np.testing.assert_allclose(q, np.round(q), atol=1e-9)
    again = open_loop(hw, [0] * 20000)
    np.testing.assert_array_equal(again.meas_dps, tr.meas_dps)
    other = open_loop(hardware(resolve(overrides=base + ["gyro.seed=2"])), [0] * 20000)
    assert not np.array_equal(other.meas_dps, tr.meas_dps)


def test_gyro_measures_inertial_rate_in_steady_state():
    cfg = resolve(flags={"scenario.name": "rocking"})
    hw = hardware(cfg)
    n = 12000
    base = 1.0 * np.ones(n * hw.pwm.periods_per_control)  # a constant base rate
    tr = open_loop(hw, [500] * n, base=base)
    # up to the 20 kHz speed ripple, which the gyro's bandwidth filters (~1e-4 deg/s)
    assert tr.meas_dps[-1] == pytest.approx(tr.plant_dps[-1] + 1.0, abs=2e-4)
    assert tr.inertial_dps[-1] == pytest.approx(tr.plant_dps[-1] + 1.0, abs=1e-12)


@pytest.mark.parametrize("preset", ["conventional", "eps1.7", "proposed"])
@pytest.mark.parametrize("controller", ["float", "fixed"])
def test_emulated_step_metrics_within_2_ms_of_the_ideal_plant(preset, controller):
    runs = {
        pl: simulate(resolve(preset, flags={"sim.plant": pl, "sim.controller": controller}))
        for pl in ("ideal", "emulated")
    }
    for key in ("rise_time_10_90_ms", "settling_time_2pct_ms", "settling_time_5pct_ms"):
        a, b = runs["ideal"].metrics[key], runs["emulated"].metrics[key]
        assert abs(a - b) <= 2.0, (key, a, b)


def test_derive_motor_with_another_resistance_keeps_the_plant():
    m = derive_motor(2.0, 0.05358, 0.001667, 0.7588, 0.00375)
    assert m.transfer()[1:] == (pytest.approx(0.001667), pytest.approx(0.7588))


def test_viscous_friction_and_disturbance_torque_by_theory():
    """Steady state of the linear motor: K_T (V - K_E w)/R = B w + M_d."""
    cfg = resolve(overrides=["motor.viscous_nms=0.5", "motor.disturbance_nm=1.0"])
    hw = hardware(cfg)
    tr = open_loop(hw, [4000] * 6000)
    m = hw.motor
    v = applied_volts(hw, 4000)
    w = (m.k_t * v / m.r_ohm - 1.0) / (m.viscous_nms + m.k_e * m.k_t / m.r_ohm)
    assert tr.plant_dps[-1] == pytest.approx(w * R2D, rel=1e-4)


def test_gyro_sample_instant_inside_the_period():
    """With the sample 25 us after the ISR starts, the reading is the state at that tick:
    the carrier window shows a segment boundary there with the same rate."""
    cfg = resolve(overrides=["gyro.sample_offset_us=25.0", "gyro.bandwidth_hz=0.0"])
    hw = hardware(cfg)
    k = hw.pwm.periods_per_control
    tr = open_loop(hw, [2000] * 12, window=(10 * k, 10 * k + 1))
    w = tr.window
    row = np.argmin(np.abs(w[:, 0] - (10e-3 + 25e-6)))
    assert w[row, 0] == pytest.approx(10e-3 + 25e-6, abs=1e-12)
    assert w[row, 3] == pytest.approx(tr.plant_dps[10], rel=1e-12)
