"""The tests' own helpers: where the repository is, the CLI run in process (and as the
console script), the C bundles every arithmetic and law gives.

A module of its own (on pytest's ``pythonpath``), never a package ``tests``: the tests are
not a package a user installs or imports."""

from __future__ import annotations

import contextlib
import io
import os
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

from gpcemu.cli import main

ROOT = Path(__file__).resolve().parents[3]
"""The repository's root (this file is ``tests/support/gpcemu_testing/__init__.py``)."""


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
    cmd = [str(exe)] if exe.exists() else [sys.executable, "-m", "gpcemu.cli"]
    return subprocess.run(
        cmd + list(args), capture_output=True, text=True, cwd=cwd, timeout=timeout
    )


BUNDLE_KINDS = {
    "fixed": (),
    "float32": ("--controller", "float32"),
    "fixed-qp": ("--set", "controller.constraints='qp'", "--set", "controller.envelope='step'"),
    "float32-qp": ("--controller", "float32", "--set", "controller.constraints='qp'"),
}
"""The C bundles every arithmetic and law gives (``gpcemu codegen`` options)."""


BENCH_AVR_VECTORS = 50
"""The vectors of each bundle the shortened bench's AVR rows run (``make targets`` runs
every vector of each bundle on the AVR, and the suite's targets tests their checks)."""


def make_bench_args(out: str | os.PathLike) -> list[str]:
    """``make bench``, the README's command, shortened (the suite's one run of it, by
    ``tests/host_tools/experiments/test_bench.py``): one repeat of 0.05 s runs, a campaign
    of 16 runs, the AVR's rows on each bundle's first :data:`BENCH_AVR_VECTORS`, its
    figures written to ``out``; no side-by-side run against a commit
    (``tests/test_scripts.py`` runs that)."""
    return [
        "bench",
        f"BENCH_ARGS=--seconds 0.05 --repeats 1 --campaign-runs 16 "
        f"--avr-vectors {BENCH_AVR_VECTORS} --out {out}",
        "BENCH_AGAINST=",
    ]


def run_make(args: list[str], timeout: float = 1800) -> subprocess.CompletedProcess:
    """``make ARGS`` in the repository, as a user types it, with this environment's
    ``gpcemu`` first on the PATH."""
    env = dict(os.environ, PATH=f"{Path(sys.executable).parent}:{os.environ['PATH']}")
    return subprocess.run(
        ["make", *args], cwd=ROOT, capture_output=True, text=True, timeout=timeout, env=env
    )
