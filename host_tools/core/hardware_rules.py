"""The hardware a configuration describes, derived and checked: the motor's parameters, the
write latency the loop uses, the PWM block's integers and the plant's modes against the
clock tick (one group of the rules between keys, :func:`gpcemu.core.derived.check`).

>>> from gpcemu.core.config import resolve
>>> round(latency_s(resolve()) * 1e6, 3)
20.0
"""

from __future__ import annotations

import numpy as np

from gpcemu.core.design import dsp_cost
from gpcemu.core.key_spec import bad
from gpcemu.core.model import reference_params
from gpcemu.core.schema import TICK_TABLE_MAX_MIB, Config
from gpcemu.output.errors import ConfigError
from gpcemu_emulator.gyro import GyroParams
from gpcemu_emulator.hardware import plant_tables
from gpcemu_emulator.hw_plant import TickTableError, system
from gpcemu_emulator.motor import MotorParams, derive_motor
from gpcemu_emulator.pwm import PwmSetupError, pwm_setup
from gpcemu_firmware import layout as L

FASTEST_MODE_TICKS = 1.0
"""No mode of the motor and gyro faster than one clock tick (``|lambda| tick <= 1``):
the tick tables compose the one-tick exponential, which a faster mode turns into a
product of stiff factors."""
GYRO_LSBS_MAX = 2.0**31
"""At most 2^31 gyro LSBs per full scale (its word is 32 bits)."""


def _ok(ok: bool, name: str, value, allowed: str) -> None:
    if not ok:
        raise bad(name, value, allowed)


def motor_params(cfg: Config) -> MotorParams:
    """The motor: derived from eq. (23) and ``motor.r_ohm``, or as given; the load
    inertia scaled by ``plant.inertia_factor``."""
    mo = cfg.motor
    if mo.parameters == "derived":
        m = derive_motor(
            mo.r_ohm,
            cfg.plant.gain_dps_per_code,
            cfg.plant.tm_te_s2,
            cfg.plant.tm_s,
            cfg.controller.volts_per_code,
        )
    else:
        m = MotorParams(mo.r_ohm, mo.l_h, mo.k_e, mo.k_t, mo.j_kgm2)
    return MotorParams(
        m.r_ohm,
        m.l_h,
        m.k_e,
        m.k_t,
        m.j_kgm2 * cfg.plant.inertia_factor,
        mo.viscous_nms,
        mo.coulomb_nm,
        mo.disturbance_nm,
    )


def latency_s(cfg: Config) -> float:
    """The time from the ISR's start to the code's write that the loop uses: as given,
    or from the step's operation counts for its shape times the C28x cost model."""
    if cfg.dsp.latency_source == "given":
        return cfg.dsp.latency_us * 1e-6
    return dsp_cost.write_latency_s(*design_shape(cfg))


def design_shape(cfg: Config) -> tuple[int, int, int]:
    """``(p, na1, nb)`` of the configured design: horizon, measured outputs and past
    increments of the free response (as the firmware's parameter array holds them)."""
    prm = reference_params(cfg)
    return int(prm[L.PRM_P]), int(prm[L.PRM_NA1]), int(prm[L.PRM_NB])


def hardware_rules(cfg: Config) -> None:
    """The PWM block's integers, the motor's parameters, the latency and the gyro's word
    against the control period and the full scale, and (emulated plant) the modes."""
    pw, mo, gy, sim = cfg.pwm, cfg.motor, cfg.gyro, cfg.sim
    for name in ("l_h", "k_e", "k_t", "j_kgm2"):
        v = getattr(mo, name)
        if mo.parameters == "given":
            _ok(v > 0, f"motor.{name}", v, "a number > 0 (motor.parameters = 'given')")
        else:
            _ok(
                v == 0.0,
                f"motor.{name}",
                v,
                "0: it is derived from eq. (23) while "
                "motor.parameters = 'derived' (set it to 'given' to give every parameter)",
            )
    try:
        setup = pwm_setup(
            pw.clock_hz, pw.carrier_hz, pw.bus_v, cfg.controller.volts_per_code, 1.0 / sim.ts_s
        )
    except PwmSetupError as exc:
        raise ConfigError(str(exc)) from None
    table_mib = (setup.period_ticks + 1) * 28 * 8 / 2**20
    _ok(
        table_mib <= TICK_TABLE_MAX_MIB,
        "pwm.carrier_hz",
        pw.carrier_hz,
        f"a carrier period of at most {TICK_TABLE_MAX_MIB * 2**20 // (28 * 8)} clock ticks: "
        f"{setup.period_ticks} ticks at pwm.clock_hz = {pw.clock_hz:g} need "
        f"{table_mib:.0f} MiB of exact transition tables",
    )
    _ok(
        0 <= pw.dead_band_ticks < setup.tbprd,
        "pwm.dead_band_ticks",
        pw.dead_band_ticks,
        f"0 to {setup.tbprd - 1} ticks, shorter than half the carrier period",
    )
    _ok(
        mo.friction_substep_ticks <= setup.period_ticks,
        "motor.friction_substep_ticks",
        mo.friction_substep_ticks,
        f"1 to {setup.period_ticks} ticks, at most one carrier period",
    )
    lat = latency_s(cfg)
    _ok(
        gy.sample_offset_us + lat * 1e6 < 1e6 * sim.ts_s,
        "dsp.latency_us" if cfg.dsp.latency_source == "given" else "dsp.latency_source",
        cfg.dsp.latency_us if cfg.dsp.latency_source == "given" else cfg.dsp.latency_source,
        f"gyro.sample_offset_us + the latency used ({lat * 1e6:.6g} us) below the control "
        f"period ({1e6 * sim.ts_s:g} us)",
    )
    fs = cfg.firmware.rate_fullscale_dps
    _ok(
        gy.lsb_dps == 0 or fs / gy.lsb_dps <= GYRO_LSBS_MAX,
        "gyro.lsb_dps",
        gy.lsb_dps,
        f"0 or at least firmware.rate_fullscale_dps / 2^31 = {fs / GYRO_LSBS_MAX:.3g} deg/s "
        f"(a 32-bit gyro word)",
    )
    _ok(
        abs(gy.bias_dps) <= fs,
        "gyro.bias_dps",
        gy.bias_dps,
        f"within the gyro's full scale, firmware.rate_fullscale_dps = {fs:g} deg/s",
    )
    if sim.plant == "emulated":
        _poles(cfg, 1.0 / pw.clock_hz, setup.period_ticks)


def _poles(cfg: Config, tick_s: float, period_ticks: int) -> None:
    """The motor's electrical and mechanical modes and the gyro's, as the emulator's own
    linear system has them: finite, none faster than a clock tick, and their exact tables
    over a carrier period exact (built once per distinct plant, the verdict kept)."""
    m, gy = motor_params(cfg), cfg.gyro
    keys = (
        "motor.*, plant.*, controller.volts_per_code"
        if cfg.motor.parameters == "derived"
        else "motor.r_ohm, motor.l_h, motor.k_e, motor.k_t, motor.j_kgm2, motor.viscous_nms"
    ) + ", gyro.bandwidth_hz, gyro.damping, pwm.clock_hz"
    a, _ = system(m, GyroParams(gy.bandwidth_hz, gy.damping, 0.0, 0.0, 0.0, 0.0, 0))
    lam = np.linalg.eigvals(a)
    fastest = float(np.abs(lam).max()) * tick_s
    if not (np.isfinite(lam).all() and fastest <= FASTEST_MODE_TICKS):
        raise ConfigError(
            f"the plant's fastest mode is {fastest:.3g} clock ticks^-1 ({keys}; allowed: "
            f"time constants of at least one tick of pwm.clock_hz, |pole| tick <= 1)"
        )
    table = (m, gy.bandwidth_hz, gy.damping, tick_s, period_ticks)
    if table not in _TABLES_EXACT:
        if len(_TABLES_EXACT) >= TABLE_VERDICTS_MAX:
            _TABLES_EXACT.pop(next(iter(_TABLES_EXACT)))  # the oldest
        try:
            plant_tables(*table)
            _TABLES_EXACT[table] = ""
        except TickTableError as exc:
            _TABLES_EXACT[table] = str(exc)
    if _TABLES_EXACT[table]:
        raise ConfigError(
            f"{_TABLES_EXACT[table]}: the plant is too stiff for the clock tick ({keys}, "
            f"pwm.carrier_hz)"
        )


TABLE_VERDICTS_MAX = 4096
"""Plants whose tick tables' exactness is remembered (a sweep over a million rows of the
same few plants builds each plant's tables once to check them, not once a row)."""
_TABLES_EXACT: dict[tuple, str] = {}
