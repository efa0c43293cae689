"""The paper's fixed-against-float section on runs whose codes are known."""

from __future__ import annotations

from types import SimpleNamespace as NS

import numpy as np
import pytest

from gpcemu.core.design import dsp_cost, fpu_cost
from gpcemu.experiments.paper_arithmetic import comparison, costs, section


def _run(codes, overflows=0):
    return NS(code=np.asarray(codes, dtype=float), metrics={"overflows": overflows})


def test_the_differences_are_pooled_over_every_period_of_every_run():
    a = NS(label="a", ref=_run([0, 0, 0]), fixed=_run([1, -2, 0]), f32=_run([0, 0, 1]))
    b = NS(label="b", ref=_run([5, 5]), fixed=_run([5, 8], overflows=2), f32=_run([5, 5]))
    qp = NS(label="qp", ref=_run([0]), fixed=_run([100]), f32=None)  # not both ran: left out
    exps = [NS(key="x", cases=[a, qp]), NS(key="y", cases=[b])]
    cmp = comparison(exps)
    assert cmp["runs"] == 2 and cmp["periods"] == 5
    assert cmp["fixed"]["max_code_diff"] == 3 and cmp["fixed"]["where"] == "y / b"
    assert cmp["fixed"]["rms_code_diff"] == pytest.approx(np.sqrt((1 + 4 + 9) / 5))
    assert cmp["f32"]["max_code_diff"] == 1 and cmp["f32"]["where"] == "x / a"
    assert cmp["fixed"]["overflows"] == 2 and "overflows" not in cmp["f32"]
    lines, data = section(exps, (6, 3, 2))
    assert data["comparison"] == cmp
    assert any(line.startswith("| Q-format (int32) | 3 | y / b | 1.673 | 2 |") for line in lines)


def test_the_costs_are_the_two_c28x_models_at_the_shape():
    c = costs(6, 3, 2)
    q, f = dsp_cost.CostModel(), fpu_cost.FpuCostModel()
    assert (
        c["fixed"]["isr_cycles"] == q.step_cycles(dsp_cost.step_op_counts(6, 3, 2)) + q.isr_cycles()
    )
    assert (
        c["f32"]["isr_cycles"]
        == f.step_cycles(fpu_cost.step_op_counts_f32(6, 3, 2)) + f.isr_cycles()
    )
    assert c["fixed"]["table_words"] == c["f32"]["table_words"] == 6 * (1 + 3 + 2)
    assert c["fixed"]["state_words"] == c["f32"]["state_words"] + 1  # the overflow count
