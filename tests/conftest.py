"""Shared fixtures for the tests (their helpers are :mod:`gpcemu_testing`)."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from gpcemu.cli import ONE_BLAS_THREAD
from gpcemu_testing import BUNDLE_KINDS, run_cli

for _var, _value in ONE_BLAS_THREAD.items():  # the suite owns its process, as gpcemu does
    os.environ.setdefault(_var, _value)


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
