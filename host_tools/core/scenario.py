"""The configured scenario's signals: the set-point and the base (carrier) rate of every
control period.

>>> from gpcemu.core.config import resolve
>>> t_s, sp, base = scenario_signals(resolve(preset="proposed"), count=3)
>>> t_s.tolist(), n_samples(resolve(preset="proposed"))
([0.0, 0.001, 0.002], 300)
"""

from __future__ import annotations

import numpy as np

from gpcemu.core.schema import Config, duration_s
from gpcemu_emulator.scenarios import signals

__all__ = ["n_samples", "scenario_signals"]


def n_samples(cfg: Config) -> int:
    """The run's number of control periods."""
    return int(round(duration_s(cfg) / cfg.sim.ts_s))


def scenario_signals(
    cfg: Config, start: int = 0, count: int | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(t_s, rate_ref_dps, base_rate_dps)`` of the configured scenario: the whole run,
    or its samples ``start .. start + count - 1``."""
    s, ts = cfg.scenario, cfg.sim.ts_s
    n = n_samples(cfg) - start if count is None else count
    amp = s.step_dps if s.name == "step" else s.square_amplitude_dps
    sp, base = signals(
        s.name,
        n,
        ts,
        amplitude_dps=amp,
        period_s=s.square_period_s,
        duty=s.square_duty,
        rocking_deg=s.rocking_amplitude_deg,
        rocking_hz=s.rocking_freq_hz,
        start=start,
    )
    return (start + np.arange(n)) * ts, sp, base
