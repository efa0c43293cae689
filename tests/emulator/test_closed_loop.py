"""Closed loop on the ideal plant: tracking, settling, and the paper's ordering."""

from __future__ import annotations

import numpy as np
import pytest

from gpcemu.core import model
from gpcemu.core.config import resolve
from gpcemu.core.simulate import simulate

IDEAL = ["sim.plant='ideal'"]


def perfect_model_sets(cfg):
    num, den = model.discrete_plant(cfg)
    return [f"model.num={num}", f"model.den={den}"]


@pytest.mark.parametrize("preset", ["conventional", "proposed"])
def test_perfect_model_tracks_with_zero_steady_state_error(preset):
    """ZOH model = the exact discrete plant; the run checks no constraint is active."""
    base = resolve(preset, overrides=["model.discretization='zoh'"])
    sets = (
        perfect_model_sets(base) + ["model.discretization='zoh'", "scenario.duration_s=1.5"] + IDEAL
    )
    run = simulate(resolve(preset, overrides=sets))
    assert run.metrics["code_peak"] < 12000  # no clamp engaged
    tail = run.rate_meas_dps[-200:]
    # what is left is the code's rounding to an integer: below one code's worth of rate
    assert np.abs(tail - 5.0).max() < 0.05358 and abs(run.metrics["steady_state_error_dps"]) < 0.01


@pytest.mark.parametrize("preset", ["conventional", "eps1.7", "proposed"])
@pytest.mark.parametrize("scenario", ["step", "square"])
def test_every_preset_settles_with_the_papers_model(preset, scenario):
    run = simulate(resolve(preset, overrides=IDEAL, flags={"scenario.name": scenario}))
    m = run.metrics
    assert m["settling_time_2pct_ms"] is not None and m["settling_time_2pct_ms"] < 60.0
    assert abs(m["steady_state_error_dps"]) < 0.01


def test_proposed_beats_conventional():
    conv = simulate(resolve("conventional", overrides=IDEAL)).metrics
    prop = simulate(resolve("proposed", overrides=IDEAL)).metrics
    assert prop["settling_time_5pct_ms"] < conv["settling_time_5pct_ms"]
    assert prop["settling_time_2pct_ms"] <= conv["settling_time_2pct_ms"]


def test_rocking_residual_is_small_and_ordered():
    amps = {
        p: simulate(resolve(p, overrides=IDEAL, flags={"scenario.name": "rocking"})).metrics
        for p in ("conventional", "eps1.7", "proposed")
    }
    base_amp = 2.0 * 2 * np.pi * 1.0  # 12.6 deg/s of base rate
    for m in amps.values():
        assert 0 < m["rate_amplitude_dps"] < 0.01 * base_amp
    assert amps["proposed"]["rate_amplitude_dps"] < amps["conventional"]["rate_amplitude_dps"]


def test_load_inertia_factor_changes_the_plant_not_the_model():
    slow = simulate(resolve("proposed", overrides=["plant.inertia_factor=4.0"] + IDEAL))
    nominal = simulate(resolve("proposed", overrides=IDEAL))
    assert not np.array_equal(slow.rate_meas_dps, nominal.rate_meas_dps)
    assert model.design(slow.config).k.tolist() == model.design(nominal.config).k.tolist()
    assert slow.metrics["settling_time_2pct_ms"] is not None
