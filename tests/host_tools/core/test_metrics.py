"""Metrics on signals whose answers are known in closed form."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gpcemu.core.metrics import all_metrics, rocking_metrics, step_metrics


def test_first_order_step():
    tau, ts = 0.02, 1e-4
    t = np.arange(0, 0.5, ts)
    y = 5.0 * (1 - np.exp(-t / tau))
    m = step_metrics(t, y, 0.0, 5.0)
    assert m["rise_time_ms"] is None  # never reaches the set-point
    assert m["rise_time_10_90_ms"] == pytest.approx(1e3 * tau * math.log(9), abs=0.01)
    assert m["settling_time_2pct_ms"] == pytest.approx(1e3 * tau * math.log(50), abs=0.01)
    assert m["settling_time_5pct_ms"] == pytest.approx(1e3 * tau * math.log(20), abs=0.01)
    assert m["overshoot_pct"] == 0.0
    assert m["iae"] == pytest.approx(5.0 * tau, rel=1e-2)  # integral of 5 e^{-t/tau}
    assert m["itse"] == pytest.approx(25.0 * tau**2 / 4, rel=1e-2)


def test_overshoot_and_first_reach():
    t = np.arange(0, 1.0, 1e-3)
    wn, z = 60.0, 0.3
    wd = wn * math.sqrt(1 - z * z)
    y = 1 - np.exp(-z * wn * t) * (np.cos(wd * t) + z / math.sqrt(1 - z * z) * np.sin(wd * t))
    m = step_metrics(t, -2.0 * y, 0.0, -2.0)  # a negative step
    assert m["overshoot_pct"] == pytest.approx(
        100 * math.exp(-z * math.pi / math.sqrt(1 - z * z)), rel=1e-3
    )
    assert m["rise_time_ms"] == pytest.approx(1e3 * (math.pi - math.acos(z)) / wd, abs=0.05)


def test_rocking_metrics_of_a_pure_sinusoid():
    f, a, ts = 2.0, 0.1, 1e-3
    t = np.arange(0, 5.0, ts)
    y = a * np.sin(2 * np.pi * f * t + 0.3)
    m = rocking_metrics(t, y, f, 1.0)
    assert m["rate_amplitude_dps"] == pytest.approx(a, rel=1e-4)
    assert m["rate_rms_dps"] == pytest.approx(a / math.sqrt(2), rel=1e-4)
    pos_rms_deg = a / (2 * np.pi * f) / math.sqrt(2)
    assert m["jitter_rms_mil"] == pytest.approx(pos_rms_deg / 0.06, rel=1e-3)
    assert m["jitter_rms_urad"] == pytest.approx(math.radians(pos_rms_deg) * 1e6, rel=1e-3)


def test_papers_stability_accuracy_decodes_from_its_rate_fluctuation():
    """docs/paper-notes.md: 0.01868 deg/s at 1 Hz is 0.035 mil when read as amplitude -> RMS."""
    t = np.arange(0, 3.0, 1e-3)
    m = rocking_metrics(t, 0.01868 * np.cos(2 * np.pi * t), 1.0, 1.0)
    assert round(m["jitter_rms_mil"], 3) == 0.035


def test_inapplicable_metrics_are_none():
    t = np.arange(0, 2.0, 1e-3)
    m = all_metrics(t, np.zeros_like(t), 0.01 * np.sin(2 * np.pi * t), np.ones_like(t), "rocking")
    assert m["rise_time_ms"] is None and m["rate_amplitude_dps"] is not None
    m = all_metrics(t, np.full_like(t, 5.0), np.full_like(t, 5.0), np.ones_like(t), "step")
    assert m["rate_amplitude_dps"] is None and m["code_peak"] == 1.0
