"""What a configuration asks for is what runs: a key with no effect under the chosen law
is refused (or, where the schema says it is ignored, is shown to change nothing); a
nonzero bound that would quantise to zero ("none" to the firmware) is refused; an option
that would write another firmware's C is refused. At the command line and the API."""

from __future__ import annotations

import pytest

from gpcemu import api
from gpcemu.core.derived import CONSTRAINED_ONLY
from gpcemu.core.schema import SPECS
from gpcemu_testing import run_cli

QP = ["--set", "controller.constraints=qp"]
SHORT = ["--duration", "0.05", "--json"]


@pytest.mark.parametrize("key", CONSTRAINED_ONLY)
def test_a_constrained_bound_under_the_clamp_is_refused(key, tmp_path):
    value = {"envelope": "'step'", "rate_limit_dps": "50.0"}[key]
    r = run_cli("simulate", *SHORT, "--set", f"controller.{key}={value}")
    assert r.returncode == 2 and f"controller.{key}" in r.stderr and "clamp" in r.stderr
    with pytest.raises(api.ConfigError, match=f"controller.{key}"):
        api.config(values={f"controller.{key}": value.strip("'")})
    ok = run_cli("simulate", *SHORT, *QP, "--set", f"controller.{key}={value}")
    assert ok.returncode == 0, ok.stderr


IGNORED = [
    k
    for k in SPECS
    if k.startswith("controller.")
    and (k.split(".")[1].startswith(("qp_", "envelope_")))
    and k.split(".")[1] not in CONSTRAINED_ONLY
]


def test_the_constrained_steps_tuning_keys_change_nothing_under_the_clamp():
    assert len(IGNORED) >= 5, IGNORED
    base = api.simulate(api.config(values={"sim.controller": "fixed", "scenario.duration_s": 0.1}))
    for k in IGNORED:
        sec, name = k.split(".")
        default = getattr(getattr(api.Config(), sec), name)
        v = default + 5 if SPECS[k].kind is int else default * 1.5
        cfg = api.config(values={"sim.controller": "fixed", "scenario.duration_s": 0.1, k: v})
        run = api.simulate(cfg)
        assert (run.traces["code"] == base.traces["code"]).all(), k
        assert run.metrics == base.metrics, k


def test_a_rate_limit_that_quantises_to_none_is_refused():
    tiny = ["--controller", "fixed", *QP, "--set", "controller.rate_limit_dps=5e-5"]
    r = run_cli("simulate", *SHORT, *tiny)
    assert r.returncode == 2 and "quantises to 0" in r.stderr, r.stderr
    c = run_cli("codegen", *tiny[2:], "--out", "/nonexistent-gpcemu/c")
    assert c.returncode == 2 and "quantises to 0" in c.stderr, c.stderr
    limit = ["--set", "controller.rate_limit_dps=7e-5", "--set", "controller.qp_iterations=12"]
    just = run_cli("simulate", *SHORT, "--controller", "fixed", *QP, *limit)
    assert just.returncode == 0, just.stderr


def test_codegen_refuses_the_float64_reference(tmp_path):
    r = run_cli("codegen", "--controller", "float", "--out", str(tmp_path / "c"))
    assert r.returncode == 2 and "fixed, float32" in r.stderr and not (tmp_path / "c").exists()
