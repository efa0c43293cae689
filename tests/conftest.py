"""Shared fixtures for the tests (their helpers are :mod:`gpcemu_testing`)."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from gpcemu.cli import ONE_BLAS_THREAD
from gpcemu_testing import BUNDLE_KINDS, run_cli

for _var, _value in ONE_BLAS_THREAD.items():  # the suite owns its process, as gpcemu does
    os.environ.setdefault(_var, _value)

LONGEST_FIRST = (
    "tests/test_wheel.py",
    "tests/host_tools/targets/test_targets.py",
    "tests/host_tools/test_signals.py",
    "tests/firmware/test_gpc_step_ir.py",
    "tests/host_tools/experiments/test_bench.py",
    "tests/host_tools/fpga/test_hdl.py",
    "tests/host_tools/campaigns/test_tune.py",
    "tests/test_readme_commands.py",
    "tests/host_tools/core/test_config_generative.py",
    "tests/host_tools/handoff/test_misra.py",
    "tests/host_tools/fpga/test_vectors.py",
)
"""The files that take longest (most of a minute or more on two workers), longest first:
``make test`` hands a worker a file at a time in this order (pytest-xdist's ``loadfile``
with ``--no-loadscope-reorder``; by default it orders files by their count of tests, and a
long file of few tests, handed out last, finished alone). Only the order changes, never
what runs."""


def pytest_collection_modifyitems(config, items):
    root = Path(str(config.rootpath))

    def rank(item) -> int:
        rel = Path(str(item.path)).relative_to(root).as_posix()
        return LONGEST_FIRST.index(rel) if rel in LONGEST_FIRST else len(LONGEST_FIRST)

    items.sort(key=rank)  # stable: the order within a file and among the rest is kept


@pytest.fixture
def cli():
    """The in-process ``run_cli`` helper as a fixture."""
    return run_cli


@pytest.fixture(scope="session")
def c_bundle(tmp_path_factory):
    """``c_bundle(kind)``: the C bundle of :data:`BUNDLE_KINDS` ``kind``, written once per
    session by the in-process CLI (treat it as read-only: copy it to change it)."""
    made: dict[str, Path] = {}

    def get(kind: str) -> Path:
        if kind not in made:
            d = tmp_path_factory.mktemp(f"bundle-{kind}") / "c"
            r = run_cli("codegen", *BUNDLE_KINDS[kind], "--out", str(d))
            assert r.returncode == 0, r.stderr
            made[kind] = d
        return made[kind]

    return get
