"""The Python API is the command line's door: every call checks its configuration again,
whole, and its other arguments from their one declaration (``api.ARGS``).

Generated from the declarations, not a list of cases: every key of the schema edited on
a ``Config`` after ``api.config`` to each value ``--set`` refuses (the schema generator's
cases) is refused by ``api.simulate`` with the CLI's one line; every declared argument of
every call, at and beyond its range and of a wrong type, is refused naming it; numpy
scalars and arrays of the right kind are taken as the values they are."""

from __future__ import annotations

import copy
import inspect

import numpy as np
import pytest

from gpcemu import api
from gpcemu.core.config import parse_value, resolve
from gpcemu.core.schema import SPECS
from gpcemu_testing.cases import NAMED_KEY, key_cases


def _refused_by_set(name: str, text: str) -> str | None:
    try:
        resolve(overrides=[f"{name}={text}"])
    except api.ConfigError as exc:
        return str(exc)
    return None


REFUSED = [
    (k, v) for k, v in key_cases(fast=True) if len(v) < 60 and _refused_by_set(k, v) is not None
]
"""The generated cases ``--set`` refuses (the others are values inside the ranges)."""


def test_every_key_has_cases_the_command_line_refuses():
    assert {k for k, _ in REFUSED} == set(SPECS)


@pytest.mark.parametrize("name,text", REFUSED, ids=[f"{k}={v}" for k, v in REFUSED])
def test_a_config_edited_out_of_range_is_refused_as_set_refuses_it(name, text):
    cfg = api.config()
    sec, k = name.split(".")
    setattr(getattr(cfg, sec), k, parse_value(text, name))  # edited behind the door
    with pytest.raises(api.ConfigError) as exc:
        api.simulate(cfg)
    assert len(str(exc.value).splitlines()) == 1 and NAMED_KEY.search(str(exc.value))


@pytest.mark.parametrize(
    "edit",
    [
        ("controller", "alpha", 1.5),
        ("sim", "controller", "fixd"),
        ("controller", "constraints", "QP"),
        ("controller", "p", 17),
        ("plant", "inertia_factor", float("nan")),
    ],
)
def test_the_issues_edits_are_refused_naming_the_key(edit):
    cfg = api.config()
    setattr(getattr(cfg, edit[0]), edit[1], edit[2])
    with pytest.raises(api.ConfigError, match=f"{edit[0]}.{edit[1]}"):
        api.simulate(cfg)


CALLS = {
    "simulate": lambda cfg, out=None: api.simulate(cfg),
    "firmware_against_reference": lambda cfg, out=None, **kw: api.firmware_against_reference(
        cfg, **kw
    ),
    "hdl": lambda cfg, out="/nonexistent-gpcemu/h", **kw: api.hdl(cfg, out, **kw),
    "sweep": lambda cfg, out="/nonexistent-gpcemu/s", **kw: api.sweep(
        cfg, {"controller.p": [4]}, out, **kw
    ),
    "codegen": lambda cfg, out="/nonexistent-gpcemu/c": api.codegen(cfg, out),
    "with_fixed_point": lambda cfg, out=None: api.with_fixed_point(cfg),
}


@pytest.mark.parametrize("call", list(CALLS))
@pytest.mark.parametrize("cfg", ["proposed", None, {"controller.p": 6}, 3])
def test_a_configuration_that_is_not_a_config_is_refused(call, cfg):
    with pytest.raises(api.ConfigError, match="allowed: a Config"):
        CALLS[call](cfg)


def _declared() -> list[tuple[str, str]]:
    """Every (call, argument) of the API whose argument is declared in ``api.ARGS``."""
    out = []
    for call in CALLS:
        for p in inspect.signature(getattr(api, call)).parameters:
            if p in api.ARGS:
                out.append((call, p))
    return out


def test_every_integer_argument_of_the_api_is_declared():
    for call in CALLS:
        for p in inspect.signature(getattr(api, call)).parameters.values():
            if p.annotation in ("int", "int | None"):
                assert p.name in api.ARGS, (call, p.name)
    assert len(_declared()) >= 6


CLI_TWINS = {"periods": "--periods", "seeds": "--seeds", "workers": "--workers", "seed": "--seed"}
"""API arguments the command line takes too (``--check-steps`` also allows 0: off)."""


@pytest.mark.parametrize("arg,flag", CLI_TWINS.items())
def test_the_api_and_the_command_line_allow_one_range(arg, flag):
    from gpcemu.cli import options

    opt = options.OPTS.get(flag) or options.seed("", None)
    assert (opt.lo, opt.hi) == (api.ARGS[arg].lo, api.ARGS[arg].hi), arg
    steps = options.OPTS["--check-steps"]
    assert (steps.lo, steps.hi) == (0, api.ARGS["steps"].hi)


def _bad_values(a: api.Arg) -> list:
    return [a.lo - 1, a.hi + 1, float(a.lo), "5", True, 10**30, *([] if a.none else [None])]


@pytest.mark.parametrize("call,arg", _declared())
def test_a_declared_argument_out_of_its_range_is_refused_naming_it(call, arg, tmp_path):
    cfg = api.config(values={"scenario.duration_s": 0.05})
    for v in _bad_values(api.ARGS[arg]):
        with pytest.raises(api.ConfigError, match=f"api.{call}: {arg} = "):
            CALLS[call](cfg, out=str(tmp_path / "o"), **{arg: v})
    assert not (tmp_path / "o").exists()


def test_numpy_values_are_numbers():
    cfg = api.config(
        values={
            "controller.p": np.int64(8),
            "controller.alpha": np.float64(0.8),
            "plant.inertia_factor": np.float32(2.0),
            "controller.q": np.ones(8),
        }
    )
    assert (cfg.controller.p, cfg.controller.alpha, cfg.plant.inertia_factor) == (8, 0.8, 2.0)
    assert type(cfg.controller.p) is int and cfg.controller.q == [1.0] * 8
    steps, seed = np.int64(50), np.uint32(3)  # numpy's integers, as a notebook has them
    c = api.firmware_against_reference(cfg, steps=steps, seed=seed)  # pyright: ignore[reportArgumentType]
    assert c["observed"]["steps"] == 50


@pytest.mark.parametrize("values", [{1: 2}, [("controller.p", 6)], "controller.p=6"])
def test_values_of_the_wrong_shape_are_refused(values):
    with pytest.raises(api.ConfigError):
        api.config(values=values)


def test_the_check_checks_the_configured_arithmetic_and_refuses_the_law_it_cannot():
    f32 = api.firmware_against_reference(
        api.config(values={"sim.controller": "float32"}), steps=100
    )
    assert f32["firmware"] == "float32" and f32["observed"]["code"] <= f32["bound"]["code"]
    q = api.firmware_against_reference(api.config(), steps=100)
    assert q["firmware"] == "fixed" and "formats" in q
    with pytest.raises(api.ConfigError, match="constraints"):
        api.firmware_against_reference(api.config(values={"controller.constraints": "qp"}))


def test_a_run_too_long_for_memory_says_how_to_stream_it():
    cfg = api.config(values={"scenario.duration_s": 601.0})
    with pytest.raises(api.ConfigError, match="gpcemu simulate --out"):
        api.simulate(cfg)


def test_a_config_is_not_changed_by_a_call():
    cfg = api.config()
    before = copy.deepcopy(cfg)
    api.with_fixed_point(cfg)
    assert cfg == before and SPECS
