"""The emulated hardware driven by given codes (no controller), for the emulator tests."""

from __future__ import annotations

from dataclasses import replace
from types import SimpleNamespace

import numpy as np

from gpcemu.core.build import hardware
from gpcemu_emulator.controller import OPEN_LOOP
from gpcemu_emulator.hardware import run


def hw_for(cfg, **kw):
    """The configured hardware with some fields replaced."""
    return replace(hardware(cfg), **kw)


def open_loop(hw, codes, window=(0, 0), base=None):
    """Run the hardware with ``codes`` written one per control period; the traces and
    the carrier window as attributes of one object."""
    n_car = len(codes) * hw.pwm.periods_per_control
    base = np.zeros(n_car) if base is None else base
    hr = run(hw, OPEN_LOOP, np.asarray(codes, dtype=float), base, window)
    return SimpleNamespace(**hr.traces._asdict(), window=hr.window)
