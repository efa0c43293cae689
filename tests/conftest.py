"""Shared fixtures for the tests (their helpers are :mod:`gpcemu_testing`)."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from gpcemu.cli import ONE_BLAS_THREAD
from gpcemu_testing import BUNDLE_KINDS, run_cli

for _var, _value in ONE_BLAS_THREAD.items():  # the suite owns its process, as gpcemu does
    os.environ.setdefault(_var, _value)


def pytest_collection_modifyitems(session, config, items):
    """The files that hold a slow test first, each file's tests in their order: a worker
    of the parallel tier starts on the long files while the short ones fill the end (the
    order is the same in every worker, as pytest-xdist requires)."""
    slow_files = {item.path for item in items if item.get_closest_marker("slow")}
    items.sort(key=lambda item: item.path not in slow_files)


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
