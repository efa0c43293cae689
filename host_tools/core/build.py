"""From a configuration to the objects the loops run: the hardware, the signals, the
faults. A run takes its hardware from its plan (:mod:`gpcemu.core.plan`), which builds it
here once.

>>> from gpcemu.core.config import resolve
>>> hardware(resolve(preset="proposed")).pwm.tbprd
2500
"""

from __future__ import annotations

import numpy as np

from gpcemu.core import hardware_rules
from gpcemu.core.scenario import n_samples as n_samples
from gpcemu.core.scenario import scenario_signals as scenario_signals
from gpcemu.core.schema import Config
from gpcemu_emulator.gyro import GyroParams
from gpcemu_emulator.hardware import Hardware
from gpcemu_emulator.hw_loop import GYRO_ADD, GYRO_HOLD, GYRO_REPLACE, Faults
from gpcemu_emulator.pwm import PwmSetup, pwm_setup
from gpcemu_emulator.scenarios import base_rate_dps

motor = hardware_rules.motor_params
"""The motor of a configuration (:func:`gpcemu.core.hardware_rules.motor_params`)."""


def gyro(cfg: Config) -> GyroParams:
    """The gyro's parameters."""
    g = cfg.gyro
    return GyroParams(
        g.bandwidth_hz,
        g.damping,
        g.arw_deg_rth,
        g.bias_dps,
        g.lsb_dps,
        g.sample_offset_us * 1e-6,
        g.seed,
    )


def pwm(cfg: Config) -> PwmSetup:
    """The PWM block's integer description."""
    p = cfg.pwm
    return pwm_setup(
        p.clock_hz, p.carrier_hz, p.bus_v, cfg.controller.volts_per_code, 1.0 / cfg.sim.ts_s
    )


def pwm_map_table(cfg: Config) -> dict:
    """The PWM block's code-to-compare map of ``cfg`` and its error, JSON-ready."""
    p = pwm(cfg)
    m = p.map
    return {
        "tbprd": p.tbprd,
        "gain": m.gain,
        "shift": m.shift,
        "offset": m.offset,
        "acc_bits": m.acc_bits,
        "exact": m.exact,
        "worst_ticks": m.worst_ticks,
        "worst_volts": m.worst_volts,
        "ideal_ticks_per_code": f"{p.num}/{p.den}",
    }


def hardware(cfg: Config) -> Hardware:
    """The emulated hardware of ``cfg``."""
    return Hardware(
        pwm(cfg),
        motor(cfg),
        gyro(cfg),
        cfg.pwm.modulation,
        cfg.pwm.load,
        cfg.pwm.dead_band_ticks,
        hardware_rules.latency_s(cfg),
        cfg.motor.friction_substep_ticks,
        1.0 / cfg.sim.ts_s,
    )


def carrier_base_dps(cfg: Config, hw: Hardware, n_control: int, start: int = 0) -> np.ndarray:
    """The base rate held over each carrier period (its value at the period's middle), for
    control periods ``start .. start + n_control - 1``; empty when the base is still."""
    per_s = hw.pwm.period_ticks / hw.pwm.clock_hz
    s = cfg.scenario
    k = hw.pwm.periods_per_control
    if s.name != "rocking":  # a still base: no array (the loop takes empty as zero)
        return np.zeros(0)
    return base_rate_dps(
        (np.arange(start * k, (start + n_control) * k) + 0.5) * per_s,
        s.name,
        s.rocking_amplitude_deg,
        s.rocking_freq_hz,
    )


def fault_window(cfg: Config) -> tuple[float, float] | None:
    """``(first start, last end)`` of the configured faults in seconds, or None."""
    f = cfg.faults
    spans = [
        (a, b)
        for a, b, on in (
            (f.gyro_start_s, f.gyro_end_s, f.gyro != "none"),
            (f.overrun_start_s, f.overrun_end_s, True),
            (f.bus_sag_start_s, f.bus_sag_end_s, True),
        )
        if on and b > a
    ]
    if not spans:
        return None
    return min(a for a, _ in spans), max(b for _, b in spans)


def fault_arrays(cfg: Config, start: int, count: int) -> Faults | None:
    """The faults of control periods ``start .. start + count - 1`` (None: no fault)."""
    if fault_window(cfg) is None:
        return None
    f, ts = cfg.faults, cfg.sim.ts_s
    k = start + np.arange(count)
    t = k * ts
    mode = np.zeros(count, np.int64)
    value = np.zeros(count)
    w = (t >= f.gyro_start_s) & (t < f.gyro_end_s)
    if f.gyro == "dropout":
        mode[w] = GYRO_HOLD
    elif f.gyro in ("stuck", "saturation"):
        mode[w] = GYRO_REPLACE
        fs = cfg.firmware.rate_fullscale_dps * (1.0 if f.gyro_value_dps >= 0 else -1.0)
        value[w] = f.gyro_value_dps if f.gyro == "stuck" else fs
    elif f.gyro == "bias_step":
        mode[w] = GYRO_ADD
        value[w] = f.gyro_value_dps
    elif f.gyro == "spikes":
        first = int(np.ceil(f.gyro_start_s / ts - 1e-9))
        spike = w & ((k - first) % f.gyro_spike_every == 0)
        mode[spike] = GYRO_ADD
        value[spike] = f.gyro_value_dps
    skip = (t >= f.overrun_start_s) & (t < f.overrun_end_s)
    sag = (t >= f.bus_sag_start_s) & (t < f.bus_sag_end_s)
    bus = np.where(sag, f.bus_sag_v, cfg.pwm.bus_v)
    return Faults(mode, value, skip, bus)
