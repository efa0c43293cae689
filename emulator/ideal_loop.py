"""The closed loop on the ideal plant, compiled whole: no Python per step.

Per period ``n``: the gyro reads ``y = x[0] + base[n]`` (inertial rate = rate
relative to the base + base rate), the controller computes the code from ``y`` and
the set-point, and the plant is advanced over the period with that code held.
The code computed from ``y(n)`` first shows in ``y(n+1)`` (one-sample delay).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from gpcemu_emulator.controller import isr
from gpcemu_firmware.jit import kernel


class IdealTraces(NamedTuple):
    """Per-period traces of an ideal-plant run (filled by :func:`run_ideal`)."""

    meas_dps: np.ndarray  # the rate the controller was given
    plant_dps: np.ndarray  # the plant's rate relative to the base
    code: np.ndarray  # the code written
    pred_dps: np.ndarray  # the controller's one-step prediction
    corr_dps: np.ndarray  # its correction scalar

    @classmethod
    def empty(cls, n: int) -> IdealTraces:
        return cls(*(np.zeros(n) for _ in cls._fields))


@kernel()
def run_ideal(ctrl, ad, bd, sp_dps, base_dps, out, sil):
    """Run ``len(sp_dps)`` periods of ``ctrl`` (:class:`gpcemu_emulator.controller.Controller`)
    on the plant ``x <- ad x + bd code``; write the traces into ``out``; ``sil`` as in
    :func:`gpcemu_emulator.controller.isr`."""
    st, prm, qs, qp, rate_frac = ctrl  # unpacked once: no refcount per period
    meas_dps, plant_dps, code, pred_dps, corr_dps = out
    x0 = 0.0
    x1 = 0.0
    for n in range(sp_dps.size):
        y = x0 + base_dps[n]
        c, pred, corr = isr(st, prm, qs, qp, rate_frac, y, sp_dps[n], sil, n)
        meas_dps[n] = y
        plant_dps[n] = x0
        code[n] = c
        pred_dps[n] = pred
        corr_dps[n] = corr
        x0, x1 = (
            ad[0, 0] * x0 + ad[0, 1] * x1 + bd[0] * c,
            ad[1, 0] * x0 + ad[1, 1] * x1 + bd[1] * c,
        )
