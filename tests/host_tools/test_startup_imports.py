"""What a command loads before it runs: ``gpcemu --help``, a command's ``--help`` and an
argument error load no numpy and no Numba (nor scipy, Dask, matplotlib): the options and
the configuration's vocabulary are constants of light modules, and each command imports
the configuration and its design when it runs."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

pytestmark = pytest.mark.processes

HEAVY = ("numpy", "numba", "llvmlite", "scipy", "dask", "matplotlib", "pyarrow")
METADATA = "importlib.metadata"
"""The installed package's metadata (with the email parser it imports, about 40 ms): read
by ``--version`` and an output's manifest, when they need the version."""
PROBE = """
import atexit, json, sys
atexit.register(lambda: print(json.dumps(sorted(sys.modules)), file=sys.stderr))
sys.argv = ['gpcemu', *json.loads(sys.argv[1])]
from gpcemu.cli import main
sys.exit(main())
"""
CASES = {
    "gpcemu --help": ["--help"],
    "simulate --help": ["simulate", "--help"],
    "a bad number": ["simulate", "--duration", "x"],
    "an unknown option": ["codegen", "--no-such-option"],
    "a choice not offered": ["codegen", "--controller", "float"],
    "a missing argument": ["hdl"],
    "a value out of range": ["sweep", "--workers", "100000"],
}


@pytest.mark.parametrize("argv", CASES.values(), ids=list(CASES))
def test_the_parse_loads_nothing_heavy(argv):
    r = subprocess.run(
        [sys.executable, "-c", PROBE, json.dumps(argv)], capture_output=True, text=True
    )
    assert r.returncode in (0, 2), r.stderr
    loaded = json.loads(r.stderr.strip().splitlines()[-1])
    assert [m for m in HEAVY if m in {x.split(".")[0] for x in loaded}] == [], argv
    assert METADATA not in loaded, argv
    if r.returncode == 2:
        assert r.stderr.startswith("gpcemu: error: "), r.stderr


def test_a_command_that_runs_loads_what_it_needs():
    """The probe sees a real import: a run loads numpy and Numba."""
    r = subprocess.run(
        [sys.executable, "-c", PROBE, json.dumps(["quantize", "--json"])],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 0, r.stderr
    loaded = json.loads(r.stderr.strip().splitlines()[-1])
    assert "numpy" in loaded and "numba" in loaded and METADATA in loaded  # its manifest
