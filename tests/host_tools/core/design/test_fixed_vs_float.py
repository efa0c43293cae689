"""The fixed-point firmware against the float64 reference: per-step bound, closed loop."""

from __future__ import annotations

import numpy as np
import pytest

from gpcemu.core.config import resolve
from gpcemu.core.design.bound_check import observed_error
from gpcemu.core.design.quantize import error_bound
from gpcemu.core.model import design, firmware_spec, reference_params
from gpcemu.core.simulate import simulate
from gpcemu_testing.designs import q_words

PRESETS = ("conventional", "eps1.7", "proposed")


@pytest.mark.parametrize("preset", PRESETS)
def test_per_step_difference_is_within_the_derived_bound_and_the_bound_is_tight(preset):
    """Both steps start every period from the firmware's state (dequantised for the
    reference) and get the same quantised inputs."""
    cfg = resolve(preset)
    qz = q_words(cfg)
    bound = error_bound(qz, design(cfg), firmware_spec(cfg))
    seen = observed_error(reference_params(cfg), qz, 20_000, seed=len(preset))
    assert seen["u_code"] <= bound["u_code"]
    assert seen["u_code"] >= bound["u_code"] / 4, (seen, bound)  # a bound, not a guess
    assert seen["code"] <= bound["code"]


@pytest.fixture(scope="module")
def runs():
    out = {}
    for preset in PRESETS:
        for scenario in ("step", "square", "rocking"):
            pair = [
                simulate(
                    resolve(
                        preset,
                        flags={
                            "scenario.name": scenario,
                            "sim.controller": c,
                            "sim.plant": "ideal",
                        },
                    )
                )
                for c in ("float", "fixed")
            ]
            out[preset, scenario] = pair
    return out


AMPLITUDE_DPS = 5.0


@pytest.mark.parametrize("preset", PRESETS)
@pytest.mark.parametrize("scenario", ["step", "square", "rocking"])
def test_closed_loop_metrics_and_traces_agree(runs, preset, scenario):
    ref, fix = runs[preset, scenario]
    assert fix.metrics["overflows"] == 0
    # rate traces within 0.1 % of the step amplitude
    assert np.abs(fix.rate_meas_dps - ref.rate_meas_dps).max() < 1e-3 * AMPLITUDE_DPS
    for name, a in ref.metrics.items():
        b = fix.metrics[name]
        if name in ("saturations", "overflows"):
            continue
        assert (a is None) == (b is None), name
        if a is None:
            continue
        if name.endswith("_ms"):
            assert abs(a - b) <= 1.0 or abs(a - b) <= 0.01 * abs(a), (name, a, b)
        else:
            # 1 %, with a floor of 0.1 % of the step amplitude for values near zero
            floor = {"steady_state_error_dps": 1e-3 * AMPLITUDE_DPS, "overshoot_pct": 0.1}
            assert abs(a - b) <= max(0.01 * abs(a), floor.get(name, 0.0)), (name, a, b)
