"""The single-precision firmware against the float64 reference: each step within its
running error bound, the running bound within the a priori one, and the bound tight."""

from __future__ import annotations

import numpy as np
import pytest

from gpcemu.core.config import resolve
from gpcemu.core.design.bound_check import (
    adversarial_states,
    check_inputs,
    observed_error,
    observed_f32_error,
)
from gpcemu.core.design.float32_bound import running_bound, step_bound
from gpcemu.core.design.pack import params_f32
from gpcemu.core.model import design, firmware_spec, reference_params
from gpcemu_firmware import layout as L
from gpcemu_firmware.gpc_step_f32 import gpc_step_f32
from gpcemu_firmware.gpc_step_f64 import gpc_step_f64
from gpcemu_testing.designs import q_words

DESIGNS = [
    ("conventional", []),
    ("eps1.7", []),
    ("proposed", []),
    ("proposed", ["controller.p=1"]),
    ("proposed", ["controller.p=16"]),
    ("conventional", ["controller.correction='current'"]),
]


@pytest.mark.parametrize("preset,sets", DESIGNS, ids=str)
def test_every_step_is_within_its_running_bound_and_the_bound_is_tight(preset, sets):
    cfg = resolve(preset, overrides=sets)
    seen = observed_f32_error(reference_params(cfg), 4000, seed=len(sets))
    assert seen["worst_of_running"] <= 1.0
    assert seen["worst_of_running"] >= 0.1, seen  # a bound, not a guess
    assert seen["u_code"] <= step_bound(design(cfg), firmware_spec(cfg))["u_code"]
    assert seen["code"] <= step_bound(design(cfg), firmware_spec(cfg))["code"]


def test_the_running_bound_is_within_the_a_priori_one():
    cfg = resolve("proposed")
    fprm = reference_params(cfg)
    y, sp = check_inputs(2000, 3)
    rng = np.random.default_rng(3)
    a_priori = step_bound(design(cfg), firmware_spec(cfg))["u_code"]
    for a, b in zip(y.astype(np.float32).tolist(), sp.astype(np.float32).tolist()):
        st = np.zeros(L.ST_SIZE)  # any state within the limits the step clamps to
        st[L.ST_YH : L.ST_YH + 4] = rng.uniform(-1000, 1000, 4)
        st[L.ST_DUH : L.ST_DUH + 3] = rng.uniform(-1, 1, 3) * fprm[L.PRM_DU_MAX]
        st[L.ST_U] = rng.uniform(-1, 1) * fprm[L.PRM_U_MAX]
        st[L.ST_E] = rng.uniform(-1, 1) * fprm[L.PRM_E_MAX]
        st[L.ST_PRED] = rng.uniform(-1000, 1000)
        assert running_bound(st, fprm, a, b) <= a_priori


def test_constants_rounded_coarser_than_single_break_the_running_bound():
    """The bound counts one rounding to single per constant: constants kept to 16
    significant bits (a truncating code generator, say) leave it."""
    cfg = resolve("proposed")
    fprm = reference_params(cfg)
    coarse = (params_f32(fprm).view(np.uint32) & np.uint32(0xFFFF0000)).view(np.float32)
    y, sp = check_inputs(500, 4)
    st32 = np.zeros(L.ST_SIZE, dtype=np.float32)
    worst = 0.0
    for a, b in zip(y.astype(np.float32).tolist(), sp.astype(np.float32).tolist()):
        st64 = st32.astype(np.float64)
        bound = running_bound(st64, fprm, a, b)
        gpc_step_f64(st64, fprm, a, b)
        gpc_step_f32(st32, coarse, np.float32(a), np.float32(b))
        if bound > 0:
            worst = max(worst, abs(float(st32[L.ST_U]) - st64[L.ST_U]) / bound)
    assert worst > 1.0


def test_the_adversarial_states_reach_every_limit_and_stay_inside():
    fprm = reference_params(resolve())
    states, y, sp = adversarial_states(fprm, 4000, seed=1)
    lim = np.abs(states).max(axis=0)
    for i, name in [(L.ST_YH, "rate"), (L.ST_DUH, "du"), (L.ST_U, "u"), (L.ST_E, "E")]:
        limit = {
            "rate": fprm[L.PRM_RATE_MAX],
            "du": fprm[L.PRM_DU_MAX],
            "u": fprm[L.PRM_U_MAX],
            "E": fprm[L.PRM_E_MAX],
        }[name]
        assert lim[i] == limit, name  # reached, and never beyond
    assert np.abs(y).max() == fprm[L.PRM_RATE_MAX] == np.abs(sp).max()


def test_the_check_searches_beyond_the_typical_case():
    """The worst the check prints comes from the adversarial states: several times what
    a trajectory from rest meets (the check once printed the typical case, 70 times
    under the worst an independent search found)."""
    cfg = resolve()
    typical = observed_f32_error(reference_params(cfg), 2000, share=0.0)
    searched = observed_f32_error(reference_params(cfg), 2000)
    assert searched["u_code"] > 5 * typical["u_code"] > 0
    # the Q-format step's trajectory is
    fixed = observed_error(reference_params(cfg), q_words(cfg), 2000)
    assert fixed["adversarial_code"] <= 1  # already near its worst; within its 1 code
