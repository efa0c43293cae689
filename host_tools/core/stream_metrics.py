"""The metrics of :mod:`gpcemu.core.metrics`, accumulated chunk by chunk, for runs too long
to hold in memory.

The same definitions: the step metrics on the first set-point segment (first reach and
10-90 % rise interpolated between samples, settling at the last exit from the band,
overshoot, steady-state error over the last tenth, IAE, ITSE); the rocking metrics over
whole disturbance periods after the transient. The jitter (RMS of the integrated
residual about its mean) comes from running sums: with ``S_k`` the cumulative residual
rate and ``m`` its mean, the position is ``ts (S_k - k m)`` and its variance expands into
means of ``S``, ``S^2``, ``k S``, ``k`` and ``k^2``. Results equal those from the full
traces to rounding (tested).
"""

from __future__ import annotations

import math

import numpy as np

from gpcemu.core.metrics import METRIC_NAMES, MIL_DEG


class StepAccumulator:
    """Step metrics of the samples ``[i0, i1)`` (a step from ``y0`` to ``sp``)."""

    def __init__(self, i0: int, i1: int, y0: float, sp: float, ts: float):
        self.i0, self.i1, self.y0, self.sp, self.ts = i0, i1, y0, sp, ts
        self.amp = sp - y0
        self.tail0 = i1 - max(1, (i1 - i0) // 10)
        # first reach of each level: (index, r there, r before it)
        self.first: dict[float, tuple[int, float, float | None] | None] = dict.fromkeys(
            (0.1, 0.9, 1.0)
        )
        # last exit from each band: (index, r there), and r of the sample after it
        self.last_out: dict[float, tuple[int, float] | None] = dict.fromkeys((0.02, 0.05))
        self.after_out: dict[float, float | None] = dict.fromkeys((0.02, 0.05))
        self.prev_r = None
        self.r_max = -math.inf
        self.tail_sum = 0.0
        self.iae = 0.0
        self.itse = 0.0

    def feed(self, n0: int, y: np.ndarray) -> None:
        lo, hi = max(n0, self.i0), min(n0 + y.size, self.i1)
        if lo >= hi:
            return
        ys = y[lo - n0 : hi - n0]
        idx = np.arange(lo, hi)
        t = (idx - self.i0) * self.ts
        err = self.sp - ys
        self.iae += float(np.abs(err).sum() * self.ts)
        self.itse += float((t * err**2).sum() * self.ts)
        tail = idx >= self.tail0
        self.tail_sum += float(err[tail].sum())
        if self.amp == 0.0:
            return
        r = (ys - self.y0) / self.amp
        self.r_max = max(self.r_max, float(r.max()))
        for level, got in self.first.items():
            if got is None:
                k = np.nonzero(r >= level)[0]
                if k.size:
                    i = int(k[0])
                    r_prev = float(r[i - 1]) if i > 0 else self.prev_r
                    self.first[level] = (int(idx[i]), float(r[i]), r_prev)
        for band in self.last_out:
            if self.last_out[band] is not None and self.after_out[band] is None:
                self.after_out[band] = float(r[0])
            out = np.nonzero(np.abs(r - 1.0) > band)[0]
            if out.size:
                i = int(out[-1])
                self.last_out[band] = (int(idx[i]), float(r[i]))
                self.after_out[band] = float(r[i + 1]) if i + 1 < r.size else None
        self.prev_r = float(r[-1])

    def _crossing(self, level: float) -> float | None:
        got = self.first[level]
        if got is None:
            return None
        i, r_i, r_prev = got
        if i == self.i0 or r_prev is None:  # reached at the segment's first sample
            return 0.0
        f = (level - r_prev) / (r_i - r_prev)
        return ((i - 1 - self.i0) + f) * self.ts

    def _settling(self, band: float) -> float | None:
        got = self.last_out[band]
        if got is None:
            return 0.0
        i, r_i = got
        if i == self.i1 - 1:
            return None
        r_n = self.after_out[band]
        if r_n is None:  # cannot happen: the last exit is before the segment's last sample
            return None
        d0, d1 = abs(r_i - 1.0) - band, abs(r_n - 1.0) - band
        f = d0 / (d0 - d1) if d0 != d1 else 1.0
        return ((i - self.i0) + f) * self.ts

    def result(self) -> dict:
        def ms(v):
            return None if v is None else 1e3 * v

        out = {
            "steady_state_error_dps": self.tail_sum / (self.i1 - self.tail0),
            "iae": self.iae,
            "itse": self.itse,
        }
        if self.amp == 0.0:
            return {
                **dict.fromkeys(
                    (
                        "rise_time_ms",
                        "rise_time_10_90_ms",
                        "settling_time_2pct_ms",
                        "settling_time_5pct_ms",
                        "overshoot_pct",
                    )
                ),
                **out,
            }
        t10, t90 = self._crossing(0.1), self._crossing(0.9)
        return {
            "rise_time_ms": ms(self._crossing(1.0)),
            "rise_time_10_90_ms": ms(None if t10 is None or t90 is None else t90 - t10),
            "settling_time_2pct_ms": ms(self._settling(0.02)),
            "settling_time_5pct_ms": ms(self._settling(0.05)),
            "overshoot_pct": float(max(0.0, 100.0 * (self.r_max - 1.0))),
            **out,
        }


class RockingAccumulator:
    """Rocking metrics of the samples ``[i0, i1)``."""

    def __init__(self, i0: int, i1: int, ts: float):
        self.i0, self.i1, self.ts = i0, i1, ts
        self.n = 0
        self.s = 0.0  # running sum of y (S_k)
        self.sum_y = self.sum_y2 = 0.0
        self.sum_s = self.sum_s2 = self.sum_ks = 0.0
        self.y_max, self.y_min = -math.inf, math.inf

    def feed(self, n0: int, y: np.ndarray) -> None:
        lo, hi = max(n0, self.i0), min(n0 + y.size, self.i1)
        if lo >= hi:
            return
        ys = y[lo - n0 : hi - n0]
        s = self.s + np.cumsum(ys)
        k = np.arange(self.n + 1, self.n + ys.size + 1, dtype=np.float64)
        self.sum_y += float(ys.sum())
        self.sum_y2 += float((ys**2).sum())
        self.sum_s += float(s.sum())
        self.sum_s2 += float((s**2).sum())
        self.sum_ks += float((k * s).sum())
        self.y_max, self.y_min = max(self.y_max, float(ys.max())), min(self.y_min, float(ys.min()))
        self.s = float(s[-1])
        self.n += ys.size

    def result(self) -> dict:
        n = self.n
        m = self.sum_y / n
        mk, mk2 = (n + 1) / 2.0, (n + 1) * (2 * n + 1) / 6.0
        ms, ms2, mks = self.sum_s / n, self.sum_s2 / n, self.sum_ks / n
        var = (ms2 - ms * ms) - 2 * m * (mks - mk * ms) + m * m * (mk2 - mk * mk)
        pos_rms_deg = self.ts * math.sqrt(max(var, 0.0))
        return {
            "rate_amplitude_dps": 0.5 * (self.y_max - self.y_min),
            "rate_rms_dps": math.sqrt(self.sum_y2 / n),
            "jitter_rms_urad": pos_rms_deg * math.pi / 180.0 * 1e6,
            "jitter_rms_mil": pos_rms_deg / MIL_DEG,
        }


class StreamMetrics:
    """Every metric of :data:`gpcemu.core.metrics.METRIC_NAMES` for a run of ``n`` samples,
    fed chunk by chunk. ``segment`` is ``(i0, i1, y0, sp)`` for the step scenarios,
    ``rocking`` is ``(i0, i1)`` (or None when not one whole period remains)."""

    def __init__(self, ts: float, segment=None, rocking=None):
        self.step: StepAccumulator | None = None
        self.rock: RockingAccumulator | None = None
        if segment:
            i0, i1, y0, sp = segment
            self.step = StepAccumulator(i0, i1, y0, sp, ts)
        if rocking:
            self.rock = RockingAccumulator(rocking[0], rocking[1], ts)
        self.code_peak = 0.0

    def feed(self, n0: int, y: np.ndarray, code: np.ndarray) -> None:
        if self.step:
            self.step.feed(n0, y)
        if self.rock:
            self.rock.feed(n0, y)
        self.code_peak = max(self.code_peak, float(np.abs(code).max()))

    def result(self) -> dict:
        out = dict.fromkeys(METRIC_NAMES)
        if self.step:
            out.update(self.step.result())
        if self.rock:
            out.update(self.rock.result())
        out["code_peak"] = self.code_peak
        return out


class RecoveryAccumulator:
    """``recovery_time_ms``: after faults over ``[start, end)`` (sample indices), the time
    from ``end`` until the tracking error ``|y - SP|`` is back inside, and stays inside,
    the band ``max(2 % of |SP|, 3 x its RMS over the 100 ms before the fault, 1e-6
    deg/s)``: what the loop did undisturbed; 0 if it never leaves it, None if it is still
    outside at the run's end."""

    def __init__(self, start: int, end: int, ts: float):
        self.start, self.end, self.ts = start, end, ts
        self.pre0 = max(0, start - int(round(0.1 / ts)))
        self.pre_sq = 0.0
        self.pre_n = 0
        self.band: float | None = None
        self.last_out: int | None = None
        self.n = 0

    def feed(self, n0: int, y: np.ndarray, sp: np.ndarray) -> None:
        idx = np.arange(n0, n0 + y.size)
        err = np.abs(y - sp)
        pre = (idx >= self.pre0) & (idx < self.start)
        if pre.any():
            self.pre_sq += float((err[pre] ** 2).sum())
            self.pre_n += int(pre.sum())
        after = idx >= self.end
        if after.any():
            if self.band is None:
                sp_end = float(sp[after][0])
                rms = (self.pre_sq / self.pre_n) ** 0.5 if self.pre_n else 0.0
                self.band = max(0.02 * abs(sp_end), 3.0 * rms, 1e-6)
            out = np.nonzero(after & (err > self.band))[0]
            if out.size:
                self.last_out = int(idx[out[-1]])
        self.n = n0 + y.size

    def result(self) -> float | None:
        if self.band is None:
            return None
        if self.last_out is None:
            return 0.0
        if self.last_out == self.n - 1:
            return None
        return 1e3 * (self.last_out + 1 - self.end) * self.ts
