"""A step compiled for its shape gives, call for call, the codes and states of the step
that reads its shape from the parameters."""

from __future__ import annotations

import numpy as np
import pytest

from gpcemu.core.config import resolve
from gpcemu_firmware import layout as L
from gpcemu_firmware.gpc_step import gpc_step, shaped_step, step_for
from gpcemu_testing.cases import SHAPED_CONFIGS
from gpcemu_testing.designs import q_words


@pytest.mark.parametrize("preset, sets", SHAPED_CONFIGS)
def test_shaped_step_equals_the_generic_step(preset, sets):
    qz = q_words(resolve(preset, overrides=sets))
    step = step_for(qz.prm)
    rng = np.random.default_rng(4)
    ymax = int(qz.prm[L.PRM_RATE_MAX])
    meas = rng.integers(-ymax, ymax, 4000, dtype=np.int64).astype(np.int32)
    ref = rng.integers(-ymax, ymax, 4000, dtype=np.int64).astype(np.int32)
    meas[::7] = 0  # and calm stretches where the loop would settle
    a, b = np.zeros(L.ST_SIZE, np.int32), np.zeros(L.ST_SIZE, np.int32)
    for i in range(meas.size):
        assert gpc_step(a, qz.prm, meas[i], ref[i]) == step(b, qz.prm, meas[i], ref[i])
        assert np.array_equal(a, b), i


def test_one_compiled_step_per_shape():
    qz = q_words(resolve())
    other = q_words(resolve(overrides=["controller.alpha=0.6", "controller.lam=1e-5"]))
    assert step_for(qz.prm) is step_for(other.prm)  # a tuning is data
    assert step_for(qz.prm) is not shaped_step(7, 3, 2, 2)
    with pytest.raises(ValueError, match="step shape"):
        shaped_step(17, 3, 2, 2)
