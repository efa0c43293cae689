"""Golden regression vectors: any change of the arithmetic or the quantisation fails here.

Regenerate only with ``make golden``, deliberately, giving the reason in the commit.
"""

from __future__ import annotations

import numpy as np
import pytest

from gpcemu_firmware import layout as L
from gpcemu_firmware.gpc_step import gpc_step
from gpcemu_testing.designs import q_words
from gpcemu_testing.golden_model import GoldenGpc
from gpcemu_testing.make_golden import GOLDEN_DIR, PRESETS, SCENARIOS, golden_config

CASES = [(p, s) for p in PRESETS for s in SCENARIOS]


def load(preset, scenario):
    path = GOLDEN_DIR / f"{preset}_{scenario}.npz"
    assert path.exists(), f"{path} missing: run `make golden`"
    return dict(np.load(path))


@pytest.mark.parametrize("preset,scenario", CASES)
def test_step_reproduces_the_golden_codes(preset, scenario):
    g = load(preset, scenario)
    st = np.zeros(L.ST_SIZE, dtype=np.int32)
    golden = GoldenGpc(g["prm"])
    for n, (y, sp) in enumerate(zip(g["rate_meas"].tolist(), g["rate_ref"].tolist())):
        code = gpc_step(st, g["prm"], y, sp)
        assert code == g["code"][n], f"code changed at step {n}"
        assert st[L.ST_PRED] == g["pred"][n], f"prediction changed at step {n}"
        assert golden.step(y, sp) == code
    assert st.tolist() == g["final_state"].tolist()


@pytest.mark.parametrize("preset,scenario", CASES)
def test_quantiser_reproduces_the_golden_parameters(preset, scenario):
    g = load(preset, scenario)
    prm = q_words(golden_config(preset, scenario)).prm
    changed = np.nonzero(prm != g["prm"])[0].tolist()
    assert changed == [], f"parameter words {changed} changed: the quantisation differs"
