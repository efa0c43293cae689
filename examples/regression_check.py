"""A regression check for your own tuning, as you would keep it in your own test suite.

The fixed-point firmware (the integer step the DSP runs) against its float64 reference,
step by step from the same state: the code they write may differ by the quantiser's
rounding, and by no more than the bound the quantiser derives from the Q formats it
chose. A Q format one bit too short, a constant rounded the wrong way or a shift lost in
a change of the firmware makes the observed difference leave the bound: this fails.

Run it as a script (``python examples/regression_check.py``: exit 0, or an assertion) or
collect it with pytest (``pytest examples/regression_check.py``).
"""

from __future__ import annotations

from gpcemu import api

MY_TUNING = {  # the keys of gpcemu's --set: your horizon, softening and weights
    "controller.p": 8,
    "controller.alpha": 0.8,
    "controller.lam": 4e-6,
    "controller.q_slope": 0.3,
    "plant.inertia_factor": 1.5,
}


def test_the_firmware_stays_within_its_bound_of_the_reference():
    cfg = api.config("proposed", values=MY_TUNING)
    check = api.firmware_against_reference(cfg, steps=4000)
    observed, bound = check["observed"], check["bound"]
    assert observed["code"] <= bound["code"], (observed, bound, check["formats"])
    assert observed["u_code"] <= bound["u_code"], (observed, bound, check["formats"])
    # and the closed loop on the emulated hardware still behaves
    run = api.simulate(api.with_fixed_point(cfg))
    assert run.metrics["overflows"] == 0 and run.metrics["overshoot_pct"] < 25.0, run.metrics


if __name__ == "__main__":
    test_the_firmware_stays_within_its_bound_of_the_reference()
    print("regression check: the firmware stays within the quantiser's bound of the reference")
