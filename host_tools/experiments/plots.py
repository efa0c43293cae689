"""Plots of a run: rate and set-point, code, prediction error correction."""

from __future__ import annotations

import matplotlib
import numpy as np

matplotlib.use("Agg")
import matplotlib.pyplot as plt

PLOT_POINTS = 200_000


def plot_run(run, path: str) -> None:
    """Write a three-panel PNG of ``run`` (a :class:`gpcemu.core.simulate.Run`); a run of more
    than :data:`PLOT_POINTS` samples is drawn from every k-th sample (a day-long run's
    traces are files; they are read at that stride, never whole)."""
    k = max(1, run.t_s.size // PLOT_POINTS)
    t_ms = np.asarray(run.t_s[::k]) * 1e3
    cfg = run.config
    fig, ax = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
    ax[0].plot(t_ms, np.asarray(run.rate_ref_dps[::k]), "k--", lw=1, label="set-point")
    ax[0].plot(t_ms, np.asarray(run.rate_meas_dps[::k]), lw=1.2, label="measured rate")
    ax[0].set_ylabel("rate (deg/s)")
    ax[0].legend(loc="best")
    ax[0].set_title(
        f"{cfg.scenario.name}, {cfg.controller.correction} correction, "
        f"p={cfg.controller.p}, {cfg.sim.controller} controller, "
        f"{cfg.sim.plant} plant"
    )
    ax[1].plot(t_ms, np.asarray(run.code[::k]), lw=1)
    ax[1].set_ylabel("code")
    ax[2].plot(t_ms, np.asarray(run.corr_dps[::k]), lw=1)
    ax[2].set_ylabel("correction s (deg/s)")
    ax[2].set_xlabel("time (ms)")
    for a in ax:
        a.grid(True, alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_carrier(run, path: str) -> None:
    """Write the carrier-rate window of an emulated run: bridge voltage, duty, current."""
    c = run.carrier
    t_us = (c[:, 0] - c[0, 0]) * 1e6
    t0_ms = c[0, 0] * 1e3
    fig, ax = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
    ax[0].step(t_us, c[:, 1], where="post", lw=1)
    ax[0].set_ylabel("bridge voltage (V)")
    ax[0].set_title(
        f"carrier-rate window from t = {t0_ms:.3f} ms "
        f"({run.config.pwm.modulation}, {run.config.pwm.carrier_hz / 1e3:g} kHz)"
    )
    ax[1].step(t_us, c[:, 4], where="post", lw=1)
    ax[1].set_ylabel("duty of leg A")
    ax[2].plot(t_us, c[:, 2], ".-", lw=1, ms=3)
    ax[2].set_ylabel("armature current (A)")
    ax[2].set_xlabel("time in window (us); current sampled at every switching instant")
    for a in ax:
        a.grid(True, alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
