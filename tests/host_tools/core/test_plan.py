"""A configuration is data; its plan is derived once and is the front door of every run."""

from __future__ import annotations

import numpy as np
import pytest

from gpcemu.core import plan as plan_module
from gpcemu.core.config import resolve, with_values
from gpcemu.core.plan import Plan, plan, rules
from gpcemu.core.simulate import simulate
from gpcemu.output.errors import ConfigError
from gpcemu_firmware import layout as L

BAD_RULE = ["gyro.lsb_dps=1e-300"]
"""In its own range, refused by a rule between keys (the gyro's word against the full
scale)."""


def test_resolve_parses_and_the_plan_refuses_the_rules():
    cfg = resolve(overrides=BAD_RULE)  # in range: resolve takes it
    for door in (rules, plan, simulate):
        with pytest.raises(ConfigError, match=r"gyro\.lsb_dps"):
            door(cfg)


def test_a_plan_is_kept_by_value_and_a_change_is_a_new_plan():
    cfg = resolve(flags={"sim.controller": "fixed"})
    p = plan(cfg)
    assert plan(resolve(flags={"sim.controller": "fixed"})) is p
    cfg.controller.alpha = 0.6  # edited in place: another configuration, another plan
    q = plan(cfg)
    assert q is not p and q.cfg.controller.alpha == 0.6 and p.cfg.controller.alpha == 0.73
    assert not np.array_equal(p.q_format()[0].prm, q.q_format()[0].prm)


def test_the_plan_keeps_its_own_copy_of_the_configuration():
    cfg = resolve()
    p = plan(cfg)
    cfg.scenario.step_dps = 7.0
    assert p.cfg.scenario.step_dps == 5.0 and p.cfg is not cfg


def test_a_run_carries_its_callers_configuration_and_equal_is_exact():
    """A run's ``config`` is the caller's (editing it cannot reach the kept plan), and
    values Python calls equal but a run tells apart are different plans (a set-point of
    -0.0 is not one of 0.0: its traces are -0.0)."""
    cfg = resolve(flags={"scenario.duration_s": 0.01, "scenario.step_dps": 0.0})
    run = simulate(cfg)
    assert run.config is cfg and run.config is not plan(cfg).cfg
    neg = with_values(cfg, {"scenario.step_dps": -0.0})
    assert plan(neg) is not plan(cfg)
    assert str(simulate(neg).rate_ref_dps[-1]) == "-0.0"


def test_the_memo_is_bounded():
    base = resolve(flags={"scenario.duration_s": 0.01})
    for k in range(plan_module.PLANS_MAX + 5):
        plan(with_values(base, {"scenario.step_dps": 1.0 + k}))
    assert len(plan_module._PLANS) <= plan_module.PLANS_MAX
    assert len(plan_module._PASSED) <= plan_module.PLANS_MAX


def test_the_rules_run_once_for_a_command_that_checks_then_plans(monkeypatch):
    """A door checks the rules, then plans the same configuration: one verdict. A
    refusal is not kept (it is given again, every time)."""
    calls = []
    check = plan_module.derived.check
    monkeypatch.setattr(plan_module.derived, "check", lambda c: calls.append(1) or check(c))
    cfg = resolve(flags={"scenario.duration_s": 0.0123, "scenario.step_dps": 4.321})
    plan(rules(cfg))
    plan(rules(resolve(flags={"scenario.duration_s": 0.0123, "scenario.step_dps": 4.321})))
    assert len(calls) == 1
    bad = resolve(overrides=BAD_RULE)
    for _ in range(2):
        with pytest.raises(ConfigError, match=r"gyro\.lsb_dps"):
            rules(bad)
    assert len(calls) == 3


@pytest.mark.parametrize("arith", ["fixed", "float32", "float"])
@pytest.mark.parametrize("law", ["clamp", "qp"])
def test_each_run_gets_fresh_states_and_its_own_parameters(arith, law):
    """Two runs of one plan are the same run (a state shared between runs would start the
    second where the first ended), and a run cannot change the plan's parameters."""
    cfg = resolve(
        flags={
            "sim.controller": arith,
            "controller.constraints": law,
            "scenario.duration_s": 0.1,
        }
    )
    p = plan(cfg)
    assert isinstance(p, Plan) and (p.qp_iterations > 0) == (law == "qp")
    a, b = p.controller(), p.controller()
    assert a.st is not b.st and a.prm is not b.prm and not a.st.any()
    assert a.st.dtype == {"fixed": np.int32, "float32": np.float32, "float": np.float64}[arith]
    assert (a.qp is None) == (law == "clamp")
    first, second = simulate(p), simulate(p)
    assert np.array_equal(first.code, second.code)
    assert first.metrics == second.metrics
    a.prm[L.PRM_P] = 0
    assert p.params.prm[L.PRM_P] == cfg.controller.p


def test_a_stage_refusal_names_its_keys():
    """The quantisation's refusal comes out of the plan (before a run, a bundle or a row is
    built), one line naming the keys."""
    cfg = resolve(
        overrides=["controller.constraints='qp'", "controller.qp_rate_tol_dps=1e-9"],
        flags={"sim.controller": "fixed"},
    )
    with pytest.raises(ConfigError, match=r"controller\.qp_rate_tol_dps"):
        plan(cfg)
