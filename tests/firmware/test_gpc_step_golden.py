"""The Numba firmware step equals the plain-int golden model bit for bit."""

from __future__ import annotations

from functools import cache

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gpcemu.core.config import resolve
from gpcemu.core.simulate import simulate
from gpcemu_firmware import layout as L
from gpcemu_firmware.gpc_step import gpc_step
from gpcemu_testing.designs import q_words
from gpcemu_testing.golden_model import GoldenGpc

PRESET_RUNS = [
    (p, s, d)
    for p in ("conventional", "eps1.7", "proposed")
    for s, d in (("step", 1.0), ("square", 8.0), ("rocking", 6.0))
]
VARIANTS = [
    ["controller.correction='current'"],
    ["controller.correction='weighted'"],
    ["controller.p=16"],
    ["controller.p=1"],
    ["controller.error_reference='model'"],
    ["model.discretization='zoh'"],
    ["plant.inertia_factor=4.0"],
    ["plant.inertia_factor=0.5"],
    ["controller.alpha=0.3", "controller.lam=0.0"],
    ["firmware.rate_fullscale_dps=50.0", "scenario.square_amplitude_dps=100.0"],
]
VARIANT_RUNS = [
    ("proposed", s, d, v) for v in VARIANTS for s, d in (("square", 10.0), ("rocking", 6.0))
]


def closed_loop_inputs(preset, scenario, duration, sets=(), plant="ideal"):
    cfg = resolve(
        preset,
        overrides=list(sets),
        flags={
            "scenario.name": scenario,
            "sim.controller": "fixed",
            "scenario.duration_s": duration,
            "sim.plant": plant,
        },
    )
    qz = q_words(cfg)
    run = simulate(cfg)
    return qz, qz.rate_to_q(run.rate_meas_dps), qz.rate_to_q(run.rate_ref_dps), run.code


def compare(qz, yq, spq, loop_code):
    golden = GoldenGpc(qz.prm)
    st_ = np.zeros(L.ST_SIZE, dtype=np.int32)
    for n, (y, sp) in enumerate(zip(yq.tolist(), spq.tolist())):
        code = gpc_step(st_, qz.prm, y, sp)
        assert code == golden.step(y, sp) == loop_code[n], n
    assert st_.tolist() == golden.st
    return len(yq)


@pytest.mark.slow
def test_closed_loop_traces_of_every_preset_scenario_and_variant():
    steps = 0
    for preset, scenario, dur in PRESET_RUNS:
        steps += compare(*closed_loop_inputs(preset, scenario, dur))
    for preset, scenario, dur, sets in VARIANT_RUNS:
        steps += compare(*closed_loop_inputs(preset, scenario, dur, sets))
    for preset, scenario, dur in PRESET_RUNS:  # the emulated hardware's inputs too
        steps += compare(*closed_loop_inputs(preset, scenario, min(dur, 2.0), plant="emulated"))
    assert steps >= 200_000


@cache
def params(i: int) -> np.ndarray:
    sets = [
        [],
        ["controller.p=16"],
        ["controller.p=1"],
        ["controller.correction='current'"],
        ["controller.error_reference='model'"],
        ["firmware.rate_fullscale_dps=20.0"],
    ][i]
    return q_words(resolve("proposed" if i != 0 else "conventional", overrides=sets)).prm


I32 = st.one_of(
    st.integers(-(2**31), 2**31 - 1),
    st.sampled_from([-(2**31), 2**31 - 1, 0, 1, -1]),
    st.integers(-(2**24), 2**24),
)


@settings(max_examples=150, deadline=None)
@given(st.integers(0, 5), st.lists(st.tuples(I32, I32), min_size=1, max_size=300))
def test_random_sequences_at_the_range_limits(i, seq):
    prm = params(i)
    golden = GoldenGpc(prm)
    st_ = np.zeros(L.ST_SIZE, dtype=np.int32)
    for y, sp in seq:
        assert gpc_step(st_, prm, y, sp) == golden.step(y, sp)
        assert st_.tolist() == golden.st


def test_saturation_paths_are_exercised():
    """Full-scale inputs clamp the increment and the code, and are counted."""
    prm = params(0)
    st_ = np.zeros(L.ST_SIZE, dtype=np.int32)
    golden = GoldenGpc(prm)
    for n in range(200):
        y = (2**31 - 1) if n % 7 < 3 else -(2**31)
        assert gpc_step(st_, prm, y, 0) == golden.step(y, 0)
    assert st_[L.ST_SAT] > 0 and st_.tolist() == golden.st
    assert abs(int(st_[L.ST_U])) == prm[L.PRM_U_MAX]
