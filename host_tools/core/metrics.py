"""Metrics that judge a run. Times in ms from the set-point change, rates in deg/s.

Step metrics (on the segment from a set-point change to the next one):

* ``rise_time_ms``: first reach of the set-point (0-100 %), linearly interpolated
  between samples; null if the response never reaches it.
* ``rise_time_10_90_ms``: from the first 10 % to the first 90 % crossing.
* ``settling_time_{2,5}pct_ms``: after this time the response stays within the band
  of +-2 % (+-5 %) of the step's amplitude; interpolated at the last exit.
* ``overshoot_pct``, ``steady_state_error_dps`` (mean of ``SP - y`` over the last
  10 % of the segment), ``iae`` (deg), ``itse`` ((deg/s)^2 s^2).

Rocking metrics (set-point 0, over whole disturbance periods after the transient):
``rate_amplitude_dps`` (half the peak-to-peak residual rate, the paper's "rate
fluctuation"), ``rate_rms_dps``, ``jitter_rms_urad`` and ``jitter_rms_mil`` (RMS of
the residual position about its mean, 1 mil = 0.06 deg, docs/paper-notes.md).

>>> import numpy as np
>>> t = np.arange(100) * 1e-3
>>> y = 5.0 * (1 - np.exp(-t / 0.01))
>>> m = step_metrics(t, y, 0.0, 5.0)
>>> m["rise_time_ms"], round(m["rise_time_10_90_ms"], 1), round(m["settling_time_2pct_ms"], 1)
(None, 22.0, 39.1)
"""

from __future__ import annotations

import math

import numpy as np

from gpcemu_emulator.scenarios import edges

MIL_DEG = 0.06
STEP_METRIC_NAMES = (
    "rise_time_ms",
    "rise_time_10_90_ms",
    "settling_time_2pct_ms",
    "settling_time_5pct_ms",
    "overshoot_pct",
    "steady_state_error_dps",
    "iae",
    "itse",
)
"""What a step (or a square wave's first segment) gives."""
ROCKING_METRIC_NAMES = ("rate_amplitude_dps", "rate_rms_dps", "jitter_rms_urad", "jitter_rms_mil")
"""What a rocking run gives."""
METRIC_NAMES = (*STEP_METRIC_NAMES, *ROCKING_METRIC_NAMES, "code_peak", "recovery_time_ms")


def _first_crossing(t: np.ndarray, r: np.ndarray, level: float) -> float | None:
    """First time the normalised response ``r`` reaches ``level`` (interpolated)."""
    idx = np.nonzero(r >= level)[0]
    if idx.size == 0:
        return None
    i = int(idx[0])
    if i == 0:
        return float(t[0])
    f = (level - r[i - 1]) / (r[i] - r[i - 1])
    return float(t[i - 1] + f * (t[i] - t[i - 1]))


def _settling(t: np.ndarray, r: np.ndarray, band: float) -> float | None:
    """Time after which ``|r - 1| <= band`` holds to the end; None if it never does."""
    out = np.nonzero(np.abs(r - 1.0) > band)[0]
    if out.size == 0:
        return float(t[0])
    i = int(out[-1])
    if i == r.size - 1:
        return None
    # interpolate the last exit between samples i (outside) and i+1 (inside)
    d0, d1 = abs(r[i] - 1.0) - band, abs(r[i + 1] - 1.0) - band
    f = d0 / (d0 - d1) if d0 != d1 else 1.0
    return float(t[i] + f * (t[i + 1] - t[i]))


def step_metrics(t_s: np.ndarray, rate_dps: np.ndarray, y0_dps: float, sp_dps: float) -> dict:
    """Metrics of one step from ``y0_dps`` to ``sp_dps``; ``t_s`` starts at the change.

    With no step (``sp_dps == y0_dps``: regulation at a constant set-point) the metrics
    relative to the step's amplitude (rise, settling, overshoot) are None; the error
    metrics are computed as for a step."""
    t = np.asarray(t_s, dtype=float) - float(t_s[0])
    amp = sp_dps - y0_dps
    err = sp_dps - np.asarray(rate_dps)
    ts = float(t[1] - t[0]) if t.size > 1 else 0.0
    tail = max(1, t.size // 10)
    errors = {
        "steady_state_error_dps": float(err[-tail:].mean()),
        "iae": float(np.abs(err).sum() * ts),
        "itse": float((t * err**2).sum() * ts),
    }
    if amp == 0.0:
        relative = (
            "rise_time_ms",
            "rise_time_10_90_ms",
            "settling_time_2pct_ms",
            "settling_time_5pct_ms",
            "overshoot_pct",
        )
        return {**dict.fromkeys(relative), **errors}
    r = (np.asarray(rate_dps) - y0_dps) / amp
    ms = lambda v: None if v is None else 1e3 * v
    t10, t90 = _first_crossing(t, r, 0.1), _first_crossing(t, r, 0.9)
    return {
        "rise_time_ms": ms(_first_crossing(t, r, 1.0)),
        "rise_time_10_90_ms": ms(None if t10 is None or t90 is None else t90 - t10),
        "settling_time_2pct_ms": ms(_settling(t, r, 0.02)),
        "settling_time_5pct_ms": ms(_settling(t, r, 0.05)),
        "overshoot_pct": float(max(0.0, 100.0 * (r.max() - 1.0))),
        **errors,
    }


def rocking_metrics(
    t_s: np.ndarray, rate_dps: np.ndarray, freq_hz: float, transient_s: float
) -> dict:
    """Residual rate and position over whole periods of the disturbance after
    ``transient_s``; all null if not one whole period remains."""
    t = np.asarray(t_s, dtype=float)
    ts = float(t[1] - t[0])
    per = 1.0 / freq_hz
    n_per = int(math.floor((t[-1] + ts - transient_s) / per + 1e-9))
    if n_per < 1:
        return dict.fromkeys(
            ("rate_amplitude_dps", "rate_rms_dps", "jitter_rms_urad", "jitter_rms_mil")
        )
    i0 = int(round(transient_s / ts))
    i1 = i0 + int(round(n_per * per / ts))
    y = np.asarray(rate_dps)[i0:i1]
    pos_deg = np.cumsum(y - y.mean()) * ts
    pos_rms_deg = float(np.sqrt(np.mean((pos_deg - pos_deg.mean()) ** 2)))
    return {
        "rate_amplitude_dps": float(0.5 * (y.max() - y.min())),
        "rate_rms_dps": float(np.sqrt(np.mean(y**2))),
        "jitter_rms_urad": pos_rms_deg * math.pi / 180.0 * 1e6,
        "jitter_rms_mil": pos_rms_deg / MIL_DEG,
    }


def all_metrics(
    t_s, rate_ref_dps, rate_dps, code, scenario: str, freq_hz: float = 1.0, transient_s: float = 1.0
) -> dict:
    """Every metric of :data:`METRIC_NAMES` for a run; those that do not apply are None.

    Step metrics are taken on the first set-point change (for ``square``: the first
    edge, from 0 to the amplitude, up to the next edge); a set-point that never changes
    (a zero step) is regulation over the whole run."""
    out = dict.fromkeys(METRIC_NAMES)
    sp = np.asarray(rate_ref_dps)
    if scenario in ("step", "square"):
        e = edges(sp) + [sp.size]
        i0, i1 = (e[0], e[1]) if len(e) > 1 else (0, sp.size)
        y0 = 0.0 if i0 == 0 else float(sp[i0 - 1])
        out.update(step_metrics(t_s[i0:i1], rate_dps[i0:i1], y0, float(sp[i0])))
    elif scenario == "rocking":
        out.update(rocking_metrics(t_s, rate_dps, freq_hz, transient_s))
    out["code_peak"] = float(np.abs(code).max())
    return out
