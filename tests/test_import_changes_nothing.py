"""Importing gpcemu changes nothing in the importer's process: its environment is what it
was (a notebook's BLAS threads are its own). The program sets its thread settings itself."""

from __future__ import annotations

import json
import os
import subprocess
import sys

from gpcemu_testing import ROOT

IMPORT_ALL = """
import json, os, sys
before = dict(os.environ)
import gpcemu_firmware, gpcemu_emulator, gpcemu, gpcemu.api, gpcemu.cli, gpcemu.core.simulate
print(json.dumps({k: v for k, v in os.environ.items() if before.get(k) != v}))
"""


def test_importing_the_library_leaves_the_environment_alone():
    env = {k: v for k, v in os.environ.items() if not k.endswith("_NUM_THREADS")}
    r = subprocess.run(
        [sys.executable, "-c", IMPORT_ALL], cwd=ROOT, env=env, capture_output=True, text=True
    )
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout) == {}


def test_the_program_asks_for_one_blas_thread():
    env = {k: v for k, v in os.environ.items() if not k.endswith("_NUM_THREADS")}
    code = (
        "import sys; sys.argv[0] = 'gpcemu'; import gpcemu.cli, os; "
        "print(os.environ['OPENBLAS_NUM_THREADS'])"
    )
    r = subprocess.run(
        [sys.executable, "-c", code], cwd=ROOT, env=env, capture_output=True, text=True
    )
    assert r.stdout.strip() == "1", r.stderr
