"""The constrained Numba step equals the plain-int golden model (tests/golden_qp_model.py)
bit for bit: every code, the clamp step's state and the multipliers that carry over."""

from __future__ import annotations

import numpy as np
import pytest

from gpcemu.core.config import resolve
from gpcemu.core.simulate import simulate
from gpcemu_firmware import layout as L
from gpcemu_firmware import qp_layout as Q
from gpcemu_firmware.gpc_step import gpc_qp_step
from gpcemu_testing.designs import q_words, qp_words
from gpcemu_testing.golden_qp_model import GoldenQpGpc

QP = ["controller.constraints='qp'"]
CASES = [
    ("square", QP + ["controller.envelope='step'"]),
    ("square", QP + ["controller.envelope='step'", "plant.inertia_factor=4.0"]),
    (
        "square",
        QP + ["controller.p=1", "controller.rate_limit_dps=20.0", "controller.qp_iterations=12"],
    ),
    ("rocking", QP + ["controller.correction='current'", "controller.envelope='step'"]),
    (
        "square",
        QP + ["controller.p=16", "controller.envelope='step'", "controller.qp_iterations=3"],
    ),
]


@pytest.mark.parametrize("scenario,sets", CASES, ids=str)
def test_the_constrained_step_is_the_golden_model(scenario, sets):
    cfg = resolve(
        "proposed",
        overrides=sets,
        flags={
            "sim.controller": "fixed",
            "sim.plant": "ideal",
            "scenario.name": scenario,
            "scenario.duration_s": 4.2 if scenario == "square" else 1.0,  # 3 steps
        },
    )
    qz = q_words(cfg)
    qq = qp_words(cfg, qz)
    run = simulate(cfg)
    yq, spq = qz.rate_to_q(run.rate_meas_dps), qz.rate_to_q(run.rate_ref_dps)
    golden = GoldenQpGpc(qz.prm, qq.prm)
    st = np.zeros(L.ST_SIZE, np.int32)
    qs = np.zeros(Q.QS_SIZE, np.int32)
    p = cfg.controller.p
    for n, (y, sp) in enumerate(zip(yq.tolist(), spq.tolist())):
        code = gpc_qp_step(st, qz.prm, qs, qq.prm, y, sp)
        assert code == golden.step(y, sp) == run.code[n], n
    assert st.tolist() == golden.st
    ys = qs[Q.QS_Y : Q.QS_Y + Q.ROWS_MAX].reshape(Q.GROUPS, -1)[:, :p]
    assert ys.tolist() == golden.y
    assert [int(qs[Q.QS_SP]), int(qs[Q.QS_STEP])] == [golden.sp, golden.step_dps]
