"""Run one configured experiment: build the controller and plant, run the compiled
loop, compute the metrics.

>>> from gpcemu.core.config import resolve
>>> run = simulate(resolve(preset="proposed"))
>>> run.metrics["settling_time_2pct_ms"] < 30.0
True
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from typing import Any

import numpy as np

from gpcemu.core import build
from gpcemu.core.config import Config, duration_s
from gpcemu.core.metrics import all_metrics
from gpcemu.core.model import plant_tf
from gpcemu.core.plan import Plan, plan
from gpcemu.core.qp_periods import Certifier
from gpcemu.core.stream_metrics import RecoveryAccumulator, StreamMetrics
from gpcemu.output.errors import ConfigError, InvariantError
from gpcemu.output.signals import check_signals
from gpcemu_emulator.controller import arithmetic
from gpcemu_emulator.hardware import HwSession
from gpcemu_emulator.ideal_loop import IdealTraces, run_ideal
from gpcemu_emulator.ideal_plant import zoh_matrices
from gpcemu_emulator.scenarios import edges
from gpcemu_firmware import layout as L


@dataclass
class Run:
    """Traces at the control rate and the metrics of one run."""

    config: Config
    t_s: np.ndarray
    rate_ref_dps: np.ndarray
    rate_meas_dps: np.ndarray
    rate_plant_dps: np.ndarray
    code: np.ndarray
    pred_dps: np.ndarray
    corr_dps: np.ndarray
    metrics: dict
    rate_inertial_dps: np.ndarray | None = None  # emulated plant: true inertial rate
    current_a: np.ndarray | None = None  # emulated plant: armature current
    carrier: np.ndarray | None = None  # rows (t_s, V, i A, rate deg/s, duty)
    streamed: bool = False  # the traces are the files of a chunked run (or empty)

    def traces(self) -> dict[str, np.ndarray]:
        """The traces by name (units in the names), for ``np.savez``."""
        out = {
            "t_s": self.t_s,
            "rate_ref_dps": self.rate_ref_dps,
            "rate_meas_dps": self.rate_meas_dps,
            "rate_plant_dps": self.rate_plant_dps,
            "code": self.code,
            "pred_dps": self.pred_dps,
            "corr_dps": self.corr_dps,
        }
        if self.current_a is not None and self.rate_inertial_dps is not None:
            out.update(rate_inertial_dps=self.rate_inertial_dps, current_a=self.current_a)
        if self.carrier is not None and self.carrier.size:
            for i, name in enumerate(
                (
                    "carrier_t_s",
                    "carrier_bridge_v",
                    "carrier_current_a",
                    "carrier_rate_dps",
                    "carrier_duty",
                )
            ):
                out[name] = self.carrier[:, i]
        return out


IN_MEMORY_MAX_SAMPLES = 600_000
"""Runs up to this many control periods (600 s at 1 kHz) are held in memory whole;
longer ones are advanced in chunks with bounded memory (:func:`simulate`)."""
CHUNK_SAMPLES = 60_000
TRACE_NAMES = (
    "t_s",
    "rate_ref_dps",
    "rate_meas_dps",
    "rate_plant_dps",
    "code",
    "pred_dps",
    "corr_dps",
    "rate_inertial_dps",
    "current_a",
)


def _window(cfg: Config, hw, n: int) -> tuple[int, int]:
    per_s = hw.pwm.period_ticks / hw.pwm.clock_hz
    n_car = n * hw.pwm.periods_per_control
    w0 = min(int(round(cfg.sim.carrier_trace_start_s / per_s)), n_car)
    return w0, min(w0 + cfg.sim.carrier_trace_periods, n_car)


def _recovery(cfg: Config) -> RecoveryAccumulator | None:
    w = build.fault_window(cfg)
    if w is None:
        return None
    ts = cfg.sim.ts_s
    return RecoveryAccumulator(int(np.ceil(w[0] / ts - 1e-9)), int(np.ceil(w[1] / ts - 1e-9)), ts)


CODE_MAX = 32767
"""The largest magnitude of the DSP's 16-bit code word."""


def _finish(p: Plan, ctrl, metrics: dict) -> dict:
    peak = metrics.get("code_peak")
    if peak is None or not peak <= CODE_MAX:  # also NaN: a code is a 16-bit word
        raise InvariantError(
            f"the run's code peaked at {peak!r}, outside its 16 bits (|code| <= {CODE_MAX})"
        )
    cfg = p.cfg
    fixed = arithmetic(ctrl) == "fixed"
    metrics["saturations"] = int(ctrl.st[L.ST_SAT])
    metrics["overflows"] = int(ctrl.st[L.ST_OVF]) if fixed else None
    cert = p.qp_certificate
    if cert is not None:  # the constrained solver's a priori certificate
        metrics["qp_iterations"] = cert["iterations"]
        metrics["qp_dual_gap_bound"] = cert["dual_gap"]
        metrics["qp_first_move_bound_code"] = cert["first_move_code"]
    f = cfg.faults
    if build.fault_window(cfg) is not None:  # what the DSP would count of its overruns
        n_miss = build.fault_arrays(cfg, 0, build.n_samples(cfg))
        metrics["missed_writes"] = int(n_miss.skip_write.sum()) if n_miss is not None else 0
        metrics["fault"] = {"gyro": f.gyro, "window_s": list(build.fault_window(cfg) or ())}
    return metrics


def simulate(cfg: Config | Plan, trace_dir: str | None = None, chunk: int | None = None) -> Run:
    """Run ``cfg`` (a configuration, made a plan here, or its plan) and return its traces
    and metrics.

    A run of up to :data:`IN_MEMORY_MAX_SAMPLES` is held in memory. A longer one, or any
    run given ``trace_dir`` or ``chunk``, is advanced ``chunk`` control periods at a time
    (emulated plant): the metrics accumulate chunk by chunk (:mod:`gpcemu.core.stream_metrics`)
    and the traces, if ``trace_dir`` is given, stream to ``trace_dir/NAME.npy`` (the Run's
    traces are then those files, mapped lazily); memory does not grow with the run."""
    p = cfg if isinstance(cfg, Plan) else plan(cfg)
    if trace_dir is None and chunk is None and build.n_samples(p.cfg) <= IN_MEMORY_MAX_SAMPLES:
        run = _simulate_in_memory(p)
    else:
        run = _simulate_chunked(p, trace_dir, chunk or CHUNK_SAMPLES)
    if not isinstance(cfg, Plan):
        run.config = cfg  # the caller's own, as given (the plan's copy stays the plan's)
    return run


def _stream_metrics(cfg: Config, n: int) -> StreamMetrics:
    s, ts = cfg.scenario, cfg.sim.ts_s
    if s.name == "rocking":
        per = 1.0 / s.rocking_freq_hz
        n_per = int(math.floor(((n - 1) * ts + ts - s.transient_s) / per + 1e-9))
        i0 = int(round(s.transient_s / ts))
        return StreamMetrics(
            ts, rocking=(i0, i0 + int(round(n_per * per / ts))) if n_per >= 1 else None
        )
    head = build.scenario_signals(cfg, 0, min(n, int(round(s.square_period_s / ts)) + 1))[1]
    e = edges(head)
    e = [x for x in e if x < n] + [n]
    i0, i1 = (e[0], e[1]) if len(e) > 1 else (0, n)
    return StreamMetrics(ts, segment=(i0, i1, 0.0, float(head[i0])))


def _simulate_chunked(p: Plan, trace_dir: str | None, chunk: int) -> Run:
    cfg = p.cfg
    if cfg.sim.plant != "emulated":
        raise ConfigError(
            f"sim.plant = '{cfg.sim.plant}' for a run of {duration_s(cfg):g} s "
            f"(allowed: runs longer than {IN_MEMORY_MAX_SAMPLES * cfg.sim.ts_s:g}"
            f" s and streamed traces on the emulated plant)"
        )
    n = build.n_samples(cfg)
    ctrl = p.controller()
    hw = p.hardware
    session = HwSession(hw, ctrl, _window(cfg, hw, n))
    acc = _stream_metrics(cfg, n)
    rec = _recovery(cfg)
    cert = Certifier(p) if cfg.controller.constraints == "qp" else None
    files = {}
    if trace_dir is not None:
        os.makedirs(trace_dir, exist_ok=True)
        files = {
            name: np.lib.format.open_memmap(
                os.path.join(trace_dir, f"{name}.npy"), mode="w+", dtype=np.float64, shape=(n,)
            )
            for name in TRACE_NAMES
        }
    for n0 in range(0, n, chunk):
        check_signals()  # a signal noted and swallowed: the run ends at a chunk's edge
        m = min(chunk, n - n0)
        t, sp, _ = build.scenario_signals(cfg, n0, m)
        h = session.advance(
            sp, build.carrier_base_dps(cfg, hw, m, n0), build.fault_arrays(cfg, n0, m)
        )
        acc.feed(n0, h.meas_dps, h.code)
        if rec is not None:
            rec.feed(n0, h.meas_dps, sp)
        if cert is not None:
            cert.feed(h.meas_dps, sp, h.code)
        if files:
            for name, v in zip(
                TRACE_NAMES,
                (
                    t,
                    sp,
                    h.meas_dps,
                    h.plant_dps,
                    h.code,
                    h.pred_dps,
                    h.corr_dps,
                    h.inertial_dps,
                    h.current_a,
                ),
            ):
                files[name][n0 : n0 + m] = v
    for f in files.values():
        f.flush()
    metrics = _finish(p, ctrl, acc.result() | (cert.result() if cert is not None else {}))
    if rec is not None:
        metrics["recovery_time_ms"] = rec.result()
    tr = (
        {k: np.load(os.path.join(trace_dir, f"{k}.npy"), mmap_mode="r") for k in TRACE_NAMES}
        if trace_dir is not None
        else {k: np.zeros(0) for k in TRACE_NAMES}
    )
    return Run(
        cfg,
        tr["t_s"],
        tr["rate_ref_dps"],
        tr["rate_meas_dps"],
        tr["rate_plant_dps"],
        tr["code"],
        tr["pred_dps"],
        tr["corr_dps"],
        metrics,
        rate_inertial_dps=tr["rate_inertial_dps"],
        current_a=tr["current_a"],
        carrier=session.window(),
        streamed=True,
    )


@dataclass
class Prepared:
    """An emulated run ready to advance: its session and per-period inputs."""

    session: HwSession
    base_carrier: np.ndarray
    faults: Any


def prepare_emulated(p: Plan, sp: np.ndarray, ctrl) -> Prepared:
    """The set-up of an emulated run in memory (tables, session, inputs): what
    ``gpcemu bench`` times as a run's set-up, with the controller's fresh states."""
    cfg, hw = p.cfg, p.hardware
    return Prepared(
        HwSession(hw, ctrl, _window(cfg, hw, sp.size)),
        build.carrier_base_dps(cfg, hw, sp.size),
        build.fault_arrays(cfg, 0, sp.size),
    )


def _simulate_in_memory(p: Plan) -> Run:
    """The whole run in memory."""
    cfg = p.cfg
    t, sp, base = build.scenario_signals(cfg)
    ctrl = p.controller()
    extra: dict[str, Any] = {}
    if cfg.sim.plant == "ideal":
        ad, bd = zoh_matrices(*plant_tf(cfg), cfg.sim.ts_s)
        tr = IdealTraces.empty(sp.size)
        run_ideal(ctrl, ad, bd, sp, base, tr, None)
        meas, plant, code, pred, corr = tr
    else:
        run = prepare_emulated(p, sp, ctrl)
        h = run.session.advance(sp, run.base_carrier, run.faults)
        meas, plant, code, pred, corr = h.meas_dps, h.plant_dps, h.code, h.pred_dps, h.corr_dps
        extra = {
            "rate_inertial_dps": h.inertial_dps,
            "current_a": h.current_a,
            "carrier": run.session.window(),
        }
    s = cfg.scenario
    metrics = all_metrics(t, sp, meas, code, s.name, s.rocking_freq_hz, s.transient_s)
    if cfg.controller.constraints == "qp":  # the a posteriori certificate, every period
        cert = Certifier(p)
        cert.feed(meas, sp, code)
        metrics.update(cert.result())
    rec = _recovery(cfg)
    if rec is not None:
        rec.feed(0, meas, sp)
        metrics["recovery_time_ms"] = rec.result()
    return Run(cfg, t, sp, meas, plant, code, pred, corr, _finish(p, ctrl, metrics), **extra)
