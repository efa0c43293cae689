"""The constrained step's a posteriori certificate in every period of a run
(``gpcemu.core.qp_periods``): in a run's metrics, for every arithmetic, chunk by chunk as
whole, of the replayed run and no other."""

from __future__ import annotations

import numpy as np
import pytest

from gpcemu.core.config import resolve
from gpcemu.core.plan import plan
from gpcemu.core.qp_periods import KEYS, Certifier
from gpcemu.core.simulate import simulate
from gpcemu.output.errors import InvariantError

QP = ["controller.constraints=qp", "controller.envelope=step"]


def _cfg(arith: str, **flags):
    return resolve(
        "proposed",
        overrides=QP,
        flags={"sim.controller": arith, "scenario.duration_s": 0.3, **flags},
    )


@pytest.mark.parametrize("arith", ["fixed", "float32", "float"])
def test_the_design_run_is_certified_in_every_period(arith):
    """The run the iteration count was chosen on (a step, the nominal ideal plant, 300
    periods): every period within the tolerance."""
    m = simulate(_cfg(arith, **{"sim.plant": "ideal", "scenario.name": "step"})).metrics
    tol = resolve().controller.qp_rate_tol_dps
    assert m["qp_uncertified_periods"] == 0, m
    assert 0.0 < m["qp_worst_rate_bound_dps"] <= tol and m["qp_worst_first_move_bound_code"] > 0


def test_the_rocking_start_is_counted_uncertified():
    """The paper's rocking run starts with a transient the warm-started solver does not
    absorb in its iterations: the metric says so rather than nothing."""
    m = simulate(_cfg("fixed", **{"scenario.name": "rocking"})).metrics
    assert m["qp_uncertified_periods"] > 0
    assert m["qp_worst_rate_bound_dps"] > resolve().controller.qp_rate_tol_dps


def test_chunk_by_chunk_is_the_whole_run():
    cfg = _cfg("fixed", **{"scenario.name": "square", "scenario.duration_s": 0.5})
    whole, chunked = simulate(cfg).metrics, simulate(cfg, chunk=77).metrics
    assert {k: whole[k] for k in KEYS} == {k: chunked[k] for k in KEYS}


def test_the_replay_must_give_the_runs_codes():
    cfg = _cfg("fixed", **{"scenario.name": "step"})
    run = simulate(cfg)
    other = np.asarray(run.code).copy()
    other[5] += 1
    with pytest.raises(InvariantError, match="period 5"):
        Certifier(plan(cfg)).feed(run.rate_meas_dps, run.rate_ref_dps, other)


def test_a_run_with_faults_is_not_replayed():
    cfg = resolve(
        "proposed",
        overrides=[
            *QP,
            "sim.plant=emulated",
            "faults.overrun_start_s=0.1",
            "faults.overrun_end_s=0.15",
        ],
        flags={"sim.controller": "fixed", "scenario.duration_s": 0.3},
    )
    assert {k: simulate(cfg).metrics[k] for k in KEYS} == dict.fromkeys(KEYS)


@pytest.mark.parametrize("arith", ["fixed", "float32", "float"])
def test_the_batched_certificate_is_posterior_of_each_period(arith):
    """``posterior_many`` over a run's periods gives each period's ``posterior``, and the
    run's metrics count the periods each period's own certificate leaves uncertified (a
    solver's words taken as views of its state, which the next call overwrites, certified
    every period by the last one's: float64 reported 0 uncertified periods)."""
    from gpcemu.core.design.qp import posterior, posterior_many
    from gpcemu.core.qp_periods import _replay

    cfg = _cfg(arith, **{"scenario.name": "rocking", "scenario.duration_s": 0.05})
    run = simulate(cfg)
    r = _replay(plan(cfg))
    words, prev, one = [], [], []
    for y, s in zip(run.rate_meas_dps.tolist(), run.rate_ref_dps.tolist(), strict=True):
        r.call(y, s)
        words.append(r.words())
        prev.append(r.u_prev())
        one.append(posterior(r.design, words[-1], prev[-1], r.du_max, r.u_max, r.step))
    stacked = {k: np.stack([w[k] for w in words]) for k in words[0]}
    many = posterior_many(r.design, stacked, np.array(prev), r.du_max, r.u_max, r.step)
    each = {k: np.array([o[k] for o in one]) for k in one[0]}
    np.testing.assert_allclose(many["first_move"], each["first_move"], rtol=1e-9, atol=1e-9)
    # the gap is primal minus dual, large numbers: equal to their rounding, which the
    # bounds carry as a few thousandths of a deg/s where the gap is all but 0
    for key in ("gap", "first_move_code", "rate_dps"):
        np.testing.assert_allclose(many[key], each[key], rtol=1e-6, atol=0.05)
    tol = cfg.controller.qp_rate_tol_dps
    assert ((many["rate_dps"] > tol) == (each["rate_dps"] > tol)).all()
    assert max(o["rate_dps"] for o in one) > cfg.controller.qp_rate_tol_dps  # not all trivial
    m = run.metrics
    assert m["qp_uncertified_periods"] == int((each["rate_dps"] > tol).sum())
    assert m["qp_worst_rate_bound_dps"] == pytest.approx(each["rate_dps"].max(), rel=1e-6)
