"""Refused or run clean, for every key of the schema: cases generated from the schema.

For every key (and every list element) the cases are its bounds, just outside them,
zero, negative zero, the smallest and largest floats, huge magnitudes and integers, an
integer literal of 400 digits and a wrong type; then hypothesis draws combinations of
several keys inside their ranges. The property: ``gpcemu simulate --json`` (in process)
exits 0 with strict JSON, finite metrics and sane physics (the code inside its 16 bits,
no silent accumulator overflow, the rate within what the bus can drive), or exits 2 with
exactly one stderr line naming a key; never a traceback (exit 70), never a numpy warning,
never another exit code. A key added to the schema later is covered without a new case.
The fast version takes the bounds and the absurd values; the slow one every case, and
``quantize``, ``codegen`` and ``hdl`` on the keys they read.
"""

from __future__ import annotations

import json
import math
import re

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from gpcemu.core.build import n_samples
from gpcemu.core.config import resolve
from gpcemu.core.schema import SPECS, Config
from gpcemu.core.simulate import simulate
from gpcemu.output.errors import ConfigError
from gpcemu_testing import run_cli
from gpcemu_testing.cases import NAMED_KEY, key_cases, toml_literal
from gpcemu_testing.physics_bound import rate_bound_dps

RUN_SAMPLES_MAX = 20_000
"""An accepted configuration longer than this many control periods runs shortened to it
(its own duration is validated whole; long runs themselves are test_long_runs')."""


def check_simulate(sets: list[str], controller: str = "fixed") -> str:
    """Run ``gpcemu simulate --json`` with ``--set`` ``sets``; assert the property and
    return ``"ok"`` or ``"refused"``."""
    args = [x for s in sets for x in ("--set", s)]
    try:
        cfg = resolve(overrides=sets)
    except ConfigError:
        cfg = None  # the command must refuse it the same way: judged below
    flags: dict = {"sim.controller": controller}
    if cfg is not None and n_samples(cfg) > RUN_SAMPLES_MAX:
        args += ["--duration", repr(RUN_SAMPLES_MAX * cfg.sim.ts_s)]
        flags["scenario.duration_s"] = RUN_SAMPLES_MAX * cfg.sim.ts_s
    r = run_cli("simulate", "--controller", controller, *args, "--json")
    outcome = _judge(r, sets, json_metrics=True, controller=controller)
    if outcome == "ok":
        check_physics(resolve(overrides=sets, flags=flags), sets)
    return outcome


def check_physics(cfg: Config, sets) -> None:
    """The rate stays within what the plant can reach from the bus (or the code), and the
    code within its configured bound: an accepted run is a physical one."""
    run = simulate(cfg)
    peak = float(np.abs(run.rate_plant_dps).max())
    assert peak <= rate_bound_dps(cfg), (sets, peak, rate_bound_dps(cfg))
    assert float(np.abs(run.code).max()) <= 32767, sets


def _numbers(v):
    if isinstance(v, dict):
        for x in v.values():
            yield from _numbers(x)
    elif isinstance(v, (int, float)) and not isinstance(v, bool):
        yield v


def _judge(r, sets, json_metrics: bool, controller: str = "") -> str:
    assert r.returncode in (0, 2), (sets, r.returncode, r.stderr[-2000:])
    lines = r.stderr.strip().splitlines()
    if r.returncode == 2:
        assert len(lines) == 1 and lines[0].startswith("gpcemu: error:"), (sets, r.stderr)
        assert NAMED_KEY.search(lines[0]) or "--set" in lines[0], (sets, lines[0])
        return "refused"
    assert not lines, (sets, r.stderr)
    if json_metrics:
        obj = json.loads(r.stdout, parse_constant=lambda c: pytest.fail(f"{sets}: {c}"))
        m = obj["metrics"]
        assert "non_finite" not in obj, (sets, obj.get("non_finite"))
        assert all(math.isfinite(v) for v in _numbers(m)), (sets, m)
        assert m["code_peak"] is not None and m["code_peak"] <= 32767, (sets, m)
        # the firmware counts every 32-bit saturation (none is silent); the float64
        # reference has no words to saturate
        if controller == "fixed":
            assert isinstance(m["overflows"], int) and m["overflows"] >= 0, (sets, m)
        else:
            assert m["overflows"] is None, (sets, m)
    return "ok"


FAST = key_cases(fast=True)
FULL = key_cases(fast=False)


@pytest.mark.parametrize("name", sorted(SPECS))
def test_every_key_is_refused_in_one_line_or_runs_clean_fast(name):
    outcomes = [check_simulate([f"{k}={v}"]) for k, v in FAST if k == name]
    assert outcomes, name


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(SPECS))
def test_every_key_is_refused_in_one_line_or_runs_clean(name):
    for k, v in FULL:
        if k == name:
            check_simulate([f"{k}={v}"], "fixed")
            check_simulate([f"{k}={v}"], "float")


@pytest.mark.parametrize("plant", ["emulated", "ideal"])
def test_the_physics_check_reaches_its_bound(plant):
    """Driven as hard as the code allows for five plant time constants, the rate comes
    within 5 % of the bound and never beyond: the bound is one the run can meet, so the
    check of every accepted run above can fail on a plant driven harder than its bus."""
    sets = ["scenario.step_dps=1e5", f'sim.plant="{plant}"', "scenario.duration_s=5.0"]
    cfg = resolve(overrides=sets)
    check_physics(cfg, sets)
    peak = float(np.abs(simulate(cfg).rate_plant_dps).max())
    print(f"{plant}: peak {peak:.1f} deg/s, {peak / rate_bound_dps(cfg):.3f} of the bound")
    assert peak >= 0.95 * rate_bound_dps(cfg), (peak, rate_bound_dps(cfg))


def test_no_key_accepts_1e300():
    """Through resolve, no numeric key and no list element accepts +-1e300."""
    for name, spec in SPECS.items():
        if spec.choices:
            continue
        for v in ("1e300", "-1e300"):
            text = f"[{v}]" if spec.kind is list else v
            with pytest.raises(ConfigError, match=re.escape(name)):
                resolve(overrides=[f"{name}={text}"])


def _inside(name):
    spec = SPECS[name]
    if spec.choices:
        return st.sampled_from(spec.choices).map(toml_literal)
    lo, hi = spec.bounds()
    if spec.kind is int:
        return st.integers(int(lo), int(hi)).map(str)
    if lo > 0 and hi / lo > 1e3:  # a wide positive range: draw its exponent
        return st.floats(math.log10(lo), math.log10(hi)).map(lambda e: repr(10.0**e))
    return st.floats(lo, hi, exclude_min=spec.gt is not None, exclude_max=spec.lt is not None).map(
        repr
    )


SCALARS = sorted(k for k, s in SPECS.items() if s.kind is not list and k != "sim.plant")


@st.composite
def combinations(draw):
    names = draw(st.lists(st.sampled_from(SCALARS), min_size=2, max_size=5, unique=True))
    return [f"{n}={draw(_inside(n))}" for n in names]


@pytest.mark.slow
@settings(
    max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow], database=None
)
@given(combinations())
def test_combinations_inside_their_ranges_are_refused_or_run_clean(sets):
    check_simulate(sets)


@settings(
    max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow], database=None
)
@given(combinations())
def test_combinations_inside_their_ranges_fast(sets):
    check_simulate(sets)


DESIGN_SECTIONS = ("plant", "model", "controller", "firmware")


@pytest.mark.slow
def test_quantize_on_the_keys_it_reads():
    for k, v in FULL:
        if k.split(".")[0] in DESIGN_SECTIONS or k == "sim.ts_s":
            _judge(run_cli("quantize", "--set", f"{k}={v}", "--json"), [k, v], False)


@pytest.mark.slow
def test_codegen_and_hdl_on_the_keys_they_read(tmp_path):
    seen: dict[str, int] = {}
    for i, (k, v) in enumerate(FAST):
        seen[k] = seen.get(k, 0) + 1
        if seen[k] > 4:  # the bounds and just outside them: each bundle costs seconds
            continue
        sec = k.split(".")[0]
        if sec in DESIGN_SECTIONS:
            out = tmp_path / f"c{i}"
            _judge(run_cli("codegen", "--set", f"{k}={v}", "--out", str(out)), [k, v], False)
        if sec == "pwm":
            out = tmp_path / f"h{i}"
            r = run_cli("hdl", "--set", f"{k}={v}", "--out", str(out), "--periods", "100")
            _judge(r, [k, v], False)


def test_every_key_has_its_cases():
    """Every key of the schema gets cases (a key added later too); ``pytest -s`` prints
    how many the fast and the slow versions run."""
    for cases in (FAST, FULL):
        per_key = {name: sum(k == name for k, _ in cases) for name in SPECS}
        assert min(per_key.values()) >= 4, min(per_key, key=lambda k: per_key[k])
    print(f"generative cases: {len(FAST)} fast, {len(FULL)} slow, over {len(SPECS)} keys")
