"""The constrained controller in the closed loop: bounds by construction, the fixed point
beside its float64 twin, and the floors the envelope is for (the paper's Fig. 8 sweep)."""

from __future__ import annotations

import numpy as np
import pytest

from gpcemu.core import model
from gpcemu.core.config import resolve
from gpcemu.core.qp_count import iterations
from gpcemu.core.simulate import simulate


def run(controller: str, envelope: str, inertia: float, plant: str = "ideal", flags=None):
    cfg = resolve(
        "proposed",
        flags={
            "controller.constraints": "qp",
            "controller.envelope": envelope,
            "sim.controller": controller,
            "sim.plant": plant,
            "plant.inertia_factor": inertia,
            **(flags or {}),
        },
    )
    return cfg, simulate(cfg)


@pytest.mark.parametrize("envelope", ["none", "step"])
@pytest.mark.parametrize("controller", ["float", "fixed"])
def test_no_code_or_increment_leaves_its_bound(controller, envelope):
    """A tight code bound and increment bound that the unconstrained moves exceed."""
    cfg, r = run(
        controller, envelope, 3.0, flags={"controller.u_max_v": 20.0, "controller.du_max_v": 5.0}
    )
    u_max, du_max = model.limits(cfg)
    steps = np.abs(np.diff(np.r_[0.0, r.code]))
    assert np.abs(r.code).max() <= round(u_max)
    assert steps.max() <= round(du_max) + 1  # + the code's rounding
    # a bound was reached: the code's, or the increment's
    assert np.abs(r.code).max() >= round(u_max) - 10 or steps.max() >= round(du_max) - 1
    if controller == "fixed":
        assert r.metrics["overflows"] == 0
    assert r.metrics["qp_iterations"] == iterations(cfg)


@pytest.mark.parametrize("envelope", ["none", "step"])
def test_the_fixed_point_follows_its_float64_twin(envelope):
    """Their iterates differ by the fixed point's rounding, which the unfinished solve
    carries into the move: within 0.1 % of the code range, and the same overshoot."""
    cfg, fx = run("fixed", envelope, 3.0)
    _, fl = run("float", envelope, 3.0)
    assert np.abs(fx.code - fl.code).max() <= 1e-3 * model.limits(cfg)[0]
    assert fx.metrics["overshoot_pct"] == pytest.approx(fl.metrics["overshoot_pct"], abs=0.05)


def test_without_active_constraints_the_qp_is_the_clamp():
    """A small step: no bound is reached, so the first move is the unconstrained one."""
    flags = {"scenario.step_dps": 0.05}
    _, qp = run("float", "none", 1.0, flags=flags)
    cfg = resolve("proposed", flags={"sim.plant": "ideal", **flags})
    clamp = simulate(cfg)
    assert qp.metrics["saturations"] == 0
    assert np.abs(qp.code - clamp.code).max() <= 1


@pytest.mark.slow
def test_the_envelope_meets_the_floors_on_the_emulated_loop():
    """Fixed point on the emulated hardware, envelope at +1 %: overshoot at most 2 % at
    every inertia of Fig. 8, and at 3x the 2 % settling at most 0.6 of the clamp's with
    a lower ITSE."""
    for inertia in (0.5, 1.0, 1.5, 2.0, 3.0, 4.0):
        _, r = run("fixed", "step", inertia, plant="emulated")
        assert r.metrics["overshoot_pct"] <= 2.0, (inertia, r.metrics["overshoot_pct"])
        assert r.metrics["overflows"] == 0
    _, qp = run("fixed", "step", 3.0, plant="emulated")
    clamp = simulate(
        resolve("proposed", flags={"sim.controller": "fixed", "plant.inertia_factor": 3.0})
    ).metrics
    assert qp.metrics["settling_time_2pct_ms"] <= 0.6 * clamp["settling_time_2pct_ms"]
    assert qp.metrics["itse"] < clamp["itse"]
