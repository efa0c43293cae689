"""Scenario signals at the control rate: set-point and base (rocking) rate.

Sample ``n`` is at ``t = n Ts``. The rocking base moves as ``A sin(2 pi f t)`` (deg),
so its rate ``A 2 pi f cos(2 pi f t)`` (deg/s) adds to the rate the gyro measures
(docs/paper-notes.md, reading 6).

>>> sp, base = signals("square", 8, 1e-3, amplitude_dps=5.0, period_s=0.004, duty=0.5)
>>> sp.tolist()
[5.0, 5.0, -5.0, -5.0, 5.0, 5.0, -5.0, -5.0]
"""

from __future__ import annotations

import numpy as np

from gpcemu_emulator.names import SCENARIOS


def signals(
    name: str,
    n: int,
    ts_s: float,
    *,
    amplitude_dps: float = 5.0,
    period_s: float = 4.0,
    duty: float = 0.5,
    rocking_deg: float = 2.0,
    rocking_hz: float = 1.0,
    start: int = 0,
) -> tuple[np.ndarray, np.ndarray]:
    """``(rate_ref_dps, base_rate_dps)`` for samples ``start .. start + n - 1`` of scenario
    ``name`` (a slice of a longer run gives the same values as the whole)."""
    k = start + np.arange(n)
    t_s = k * ts_s
    base = np.zeros(n)
    if name == "step":
        sp = np.full(n, amplitude_dps)
    elif name == "square":
        # the phase in whole samples avoids float ties at the edges
        per = int(round(period_s / ts_s))
        high = int(round(duty * period_s / ts_s))
        sp = np.where(k % per < high, amplitude_dps, -amplitude_dps)
    elif name == "rocking":
        sp = np.zeros(n)
        base = base_rate_dps(t_s, name, rocking_deg, rocking_hz)
    else:
        raise ValueError(f"scenario {name!r} (allowed: {', '.join(SCENARIOS)})")
    return np.ascontiguousarray(sp, dtype=np.float64), np.ascontiguousarray(base)


def base_rate_dps(t_s: np.ndarray, name: str, rocking_deg: float, rocking_hz: float) -> np.ndarray:
    """The base's rate at times ``t_s``: ``A 2 pi f cos(2 pi f t)`` when rocking, else 0.

    >>> base_rate_dps(np.array([0.0, 0.25]), "rocking", 2.0, 1.0).round(6).tolist()
    [12.566371, 0.0]
    """
    t = np.asarray(t_s, dtype=float)
    if name != "rocking":
        return np.zeros_like(t)
    w = 2.0 * np.pi * rocking_hz
    return rocking_deg * w * np.cos(w * t)


def edges(sp: np.ndarray) -> list[int]:
    """Sample indices where the set-point changes (0 counts as an edge from 0).

    >>> edges(np.array([5.0, 5.0, -5.0, -5.0, 5.0]))
    [0, 2, 4]
    """
    out = [0] if sp[0] != 0.0 else []
    out += [int(i) for i in np.nonzero(np.diff(sp))[0] + 1]
    return out
