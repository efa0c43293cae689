"""Assemble the emulated hardware and run its compiled loop (:mod:`gpcemu_emulator.hw_loop`)."""

from __future__ import annotations

from dataclasses import dataclass, replace
from functools import lru_cache

import numpy as np

from gpcemu_emulator.controller import Controller
from gpcemu_emulator.gyro import GyroParams, noise_sigma_dps
from gpcemu_emulator.hw_loop import (
    REG_ROWS,
    WINDOW_ROWS_PER_PERIOD,
    Faults,
    HwTraces,
    LoopParams,
    LoopState,
    run_emulated,
)
from gpcemu_emulator.hw_plant import system, tick_tables
from gpcemu_emulator.hw_segments import PeriodTables, period_tables
from gpcemu_emulator.motor import MotorParams
from gpcemu_emulator.names import LOAD_MODES, MODULATIONS
from gpcemu_emulator.pwm import PwmSetup


@dataclass(frozen=True)
class Hardware:
    """Everything the emulated loop needs besides the controller."""

    pwm: PwmSetup
    motor: MotorParams
    gyro: GyroParams
    modulation: str = "bipolar"
    load: str = "zero"
    dead_band_ticks: int = 0
    latency_s: float = 20e-6
    friction_substep_ticks: int = 100
    control_hz: float = 1000.0

    def loop_params(self, window: tuple[int, int] = (0, 0), tabulate: bool = True) -> LoopParams:
        """The compiled loop's view; ``window`` = carrier periods recorded per segment;
        ``tabulate`` False derives every period's segments (the reference of the tables)."""
        p, g, m = self.pwm, self.gyro, self.motor
        return LoopParams(
            tbprd=p.tbprd,
            periods_per_control=p.periods_per_control,
            cmp_gain=p.map.gain,
            cmp_shift=p.map.shift,
            cmp_offset=p.map.offset,
            modulation=MODULATIONS.index(self.modulation),
            load=LOAD_MODES.index(self.load),
            dead_band_ticks=self.dead_band_ticks,
            sample_ticks=round(g.sample_offset_s * p.clock_hz),
            latency_ticks=round(self.latency_s * p.clock_hz),
            gyro_filter=g.bandwidth_hz > 0,
            friction_substep_ticks=self.friction_substep_ticks,
            win_start=window[0],
            win_end=window[1],
            bus_v=p.bus_v,
            coulomb_nm=m.coulomb_nm,
            disturbance_nm=m.disturbance_nm,
            bias_dps=g.bias_dps,
            lsb_dps=g.lsb_dps,
            tick_s=1.0 / p.clock_hz,
            tabulate=tabulate,
        )


@lru_cache(maxsize=4)
def _tick_tables(motor: MotorParams, bandwidth_hz: float, damping: float, tick_s: float, n: int):
    """The tick tables of a plant: keyed on what they depend on (not, say, the gyro's
    noise or seed, so that a campaign over seeds builds them once)."""
    gyro = GyroParams(bandwidth_hz, damping, 0.0, 0.0, 0.0, 0.0, 0)
    phi, gam = tick_tables(*system(motor, gyro), tick_s, n)
    phi.flags.writeable = gam.flags.writeable = False  # shared between runs
    return phi, gam


def plant_tables(motor: MotorParams, bandwidth_hz: float, damping: float, tick_s: float, n: int):
    """The tick tables ``(Phi, Gamma)`` of ``n`` ticks of the motor and gyro, shared and
    read-only; raises :class:`gpcemu_emulator.hw_plant.TickTableError` if they cannot be exact."""
    return _tick_tables(motor, bandwidth_hz, damping, tick_s, n)


def _for_tables(hw: Hardware) -> Hardware:
    """``hw`` with what the tables do not depend on set to a fixed value (the key of
    :func:`_period_tables`): the gyro's noise, bias, quantisation, sample instant and
    seed, the write latency."""
    g = hw.gyro
    return replace(
        hw, gyro=GyroParams(g.bandwidth_hz, g.damping, 0.0, 0.0, 0.0, 0.0, 0), latency_s=0.0
    )


@lru_cache(maxsize=4)
def _period_tables(hw: Hardware) -> tuple[np.ndarray, np.ndarray, PeriodTables]:
    p = hw.pwm
    phi, gam = _tick_tables(
        hw.motor, hw.gyro.bandwidth_hz, hw.gyro.damping, 1.0 / p.clock_hz, p.period_ticks
    )
    tabs = period_tables(hw.loop_params(), phi, gam)
    for a in tabs:
        a.flags.writeable = False
    return phi, gam, tabs


@dataclass
class HwRun:
    """Control-rate traces of an emulated run, and the carrier-rate window."""

    traces: HwTraces
    window: np.ndarray  # rows of hw_loop.WINDOW_COLUMNS


class HwSession:
    """A run of the emulated hardware advanced chunk by chunk: the loop's state, the gyro's
    noise stream and the carrier window carry over, so consecutive chunks give exactly
    the traces of one call over their concatenation."""

    def __init__(self, hw: Hardware, ctrl: Controller, window: tuple[int, int] = (0, 0), sil=None):
        p = hw.pwm
        self.hw, self.ctrl, self.sil = hw, ctrl, sil
        self.phi, self.gam, self.tabs = _period_tables(_for_tables(hw))
        self.prm = hw.loop_params(window)
        self.state = LoopState.new(p.cmpa(0))
        self.win = np.zeros((max(1, (window[1] - window[0]) * WINDOW_ROWS_PER_PERIOD), 5))
        self.sigma = noise_sigma_dps(hw.gyro.arw_deg_rth, hw.control_hz)
        # the noise stream (numpy's legacy Mersenne Twister, seeded once: 80 us, so only
        # when there is noise)
        self.rng = np.random.RandomState(hw.gyro.seed) if self.sigma > 0 else None

    def advance(
        self, sp: np.ndarray, base_carrier: np.ndarray, faults: Faults | None = None
    ) -> HwTraces:
        """Run the next ``len(sp)`` control periods (``faults``: per-period arrays of
        :class:`gpcemu_emulator.hw_loop.Faults` for them, or none)."""
        n = sp.size
        out = HwTraces.empty(n)
        noise = self.sigma * self.rng.standard_normal(n) if self.rng is not None else np.zeros(0)
        run_emulated(
            self.prm,
            self.phi,
            self.gam,
            self.tabs,
            self.ctrl,
            self.state,
            np.ascontiguousarray(sp, dtype=np.float64),
            np.ascontiguousarray(base_carrier, dtype=np.float64),
            noise,
            faults if faults is not None else Faults.none(),
            out,
            self.win,
            self.sil,
        )
        return out

    def window(self) -> np.ndarray:
        """The carrier-window rows recorded so far."""
        return self.win[: self.state.regs[REG_ROWS]].copy()


def run(
    hw: Hardware,
    ctrl: Controller,
    sp: np.ndarray,
    base_carrier: np.ndarray,
    window: tuple[int, int] = (0, 0),
    sil=None,
    faults: Faults | None = None,
) -> HwRun:
    """Run ``len(sp)`` control periods; ``base_carrier`` has one base rate per carrier
    period; ``window`` = (first, end) carrier periods recorded segment by segment; ``sil``
    see :func:`gpcemu_emulator.controller.isr`."""
    session = HwSession(hw, ctrl, window, sil)
    return HwRun(session.advance(sp, base_carrier, faults), session.window())
