"""Each command's options come from one table: its ``--help`` states the default the
command really uses, and a bad value is refused in one line naming the option."""

from __future__ import annotations

import re

import pytest

from gpcemu.cli import options
from gpcemu.cli.app import COMMANDS, command, parser
from gpcemu.core.schema import Config
from gpcemu_testing import run_cli

REQUIRED = {
    "sweep": ["--out", "x"],
    "tune": ["--out", "x"],
    "codegen": ["--out", "x"],
    "hdl": ["--out", "x"],
}


def _opts(name):
    return [options.OPTS[o] if isinstance(o, str) else o for o in command(name).OPTIONS]


@pytest.mark.parametrize("name", COMMANDS)
def test_help_states_the_default_the_command_uses(name):
    r = run_cli(name, "--help")
    assert r.returncode == 0
    text = " ".join(r.stdout.split())
    args = parser().parse_args([name, *REQUIRED.get(name, [])])
    for o in _opts(name):
        dest = o.dest or o.flag.lstrip("-").replace("-", "_")
        used = getattr(args, dest)
        if o.kind is bool or o.repeat:
            continue
        if o.default is not None:
            assert used == o.default, (name, o.flag)
            assert f"(default {options._fmt(o.default)})" in text, (name, o.flag)
        elif o.config_key:  # the command passes None: the configuration's value applies
            assert used is None, (name, o.flag)
            sec, k = o.config_key.split(".")
            built_in = getattr(getattr(Config(), sec), k)
            assert f"{o.config_key}, {built_in} built in" in text, (name, o.flag)


def test_tune_runs_the_controller_its_help_names():
    """tune's help said float while it ran fixed: now one declaration gives both."""
    args = parser().parse_args(["tune", "--out", "x"])
    assert args.controller == "fixed" and args.plant == "emulated"
    assert "(default fixed)" in " ".join(run_cli("tune", "--help").stdout.split())


@pytest.mark.parametrize(
    "args,needle",
    [
        (["bench", "--repeats", "0"], "--repeats 0 (allowed: 1 to 100)"),
        (["sil", "--steps", "9" * 50], "allowed: 1000 to 100000000"),
        (["hdl", "--out", "x", "--seed", str(2**32)], "allowed: 0 to 2^32 - 1"),
        (["tune", "--out", "x", "--seed", "-1"], "allowed: 0 to 2^32 - 1"),
        (["sweep", "--out", "x", "--seed", "abc"], "--seed abc"),
        (["quantize", "--check-steps", "-5"], "--check-steps -5"),
        (["simulate", "--duration", "nan"], "--duration nan"),
        (["tune", "--out", "x", "--aggregate", "median"], "worst, mean"),
        (["sweep", "--out", "x", "--sampler", "grid"], "lhs, random, sobol"),
    ],
)
def test_a_bad_option_is_one_line_naming_it(args, needle, tmp_path):
    r = run_cli(*args, cwd=tmp_path)
    assert r.returncode == 2, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and needle in lines[0], r.stderr
    assert list(tmp_path.iterdir()) == []


def test_an_explicit_sampler_overrides_the_sweep_files(tmp_path):
    from gpcemu.campaigns.axes import read_sweep_file

    f = tmp_path / "s.toml"
    f.write_text('[samples]\nmethod = "sobol"\nn = 4\n"controller.alpha" = [0.6, 0.8]\n')
    assert read_sweep_file(str(f)).sampler == "sobol"
    r = run_cli(
        "sweep",
        "--sweep",
        str(f),
        "--sampler",
        "lhs",
        "--duration",
        "0.02",
        "--workers",
        "0",
        "--no-progress",
        "--out",
        str(tmp_path / "o"),
        "--json",
    )
    assert r.returncode == 0, r.stderr
    assert '"sampler": "lhs"' in r.stdout or re.search(r'"sampler":\s*"lhs"', r.stdout), r.stdout[
        :500
    ]


def test_the_seed_range_is_the_schemas():
    from gpcemu.core.schema import SEED_MAX, SPECS

    assert SPECS["gyro.seed"].le == SEED_MAX == options.seed("", None).hi
