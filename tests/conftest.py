"""Shared fixtures and helpers for the tests."""

from __future__ import annotations

import contextlib
import io
import os
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

from host_tools.cli import ONE_BLAS_THREAD, main

for _var, _value in ONE_BLAS_THREAD.items():  # the suite owns its process, as gpcemu does
    os.environ.setdefault(_var, _value)

ROOT = Path(__file__).resolve().parents[1]


@dataclass
class CliResult:
    """What a command printed and returned."""

    returncode: int
    stdout: str
    stderr: str


def run_cli(*args: str, cwd: str | os.PathLike | None = None) -> CliResult:
    """Run ``gpcemu ARGS`` in this process (the same ``main`` the console script calls):
    exit code, stdout and stderr as a process would give them. An exception that
    escapes ``main`` is a bug and fails the test."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.ExitStack() as stack:
        if cwd is not None:
            stack.enter_context(contextlib.chdir(cwd))
        stack.enter_context(contextlib.redirect_stdout(out))
        stack.enter_context(contextlib.redirect_stderr(err))
        try:
            rc = main(list(args))
        except SystemExit as exc:  # argparse's --help
            rc = exc.code if isinstance(exc.code, int) else 0
    return CliResult(rc, out.getvalue(), err.getvalue())


def run_cli_process(
    *args: str, cwd: str | os.PathLike | None = None, timeout: float = 300
) -> subprocess.CompletedProcess:
    """Run the real ``gpcemu`` console script as a process (signals, exit codes)."""
    exe = Path(sys.executable).parent / "gpcemu"
    cmd = [str(exe)] if exe.exists() else [sys.executable, "-m", "host_tools.cli"]
    return subprocess.run(
        cmd + list(args), capture_output=True, text=True, cwd=cwd, timeout=timeout
    )


@pytest.fixture
def cli():
    """The in-process ``run_cli`` helper as a fixture."""
    return run_cli


BUNDLE_KINDS = {
    "fixed": (),
    "float32": ("--controller", "float32"),
    "fixed-qp": ("--set", "controller.constraints='qp'", "--set", "controller.envelope='step'"),
    "float32-qp": ("--controller", "float32", "--set", "controller.constraints='qp'"),
}
"""The C bundles every arithmetic and law gives (``gpcemu codegen`` options)."""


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
