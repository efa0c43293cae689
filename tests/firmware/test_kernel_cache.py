"""Cached kernels are dropped when any source they may inline has changed."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from gpcemu_firmware.kernel_cache import guard
from gpcemu_testing import ROOT


def test_a_changed_dependency_drops_the_cached_kernels(tmp_path):
    pkg, dep = tmp_path / "loops", tmp_path / "layouts"
    for d in (pkg, dep):
        (d / "__pycache__").mkdir(parents=True)
    (pkg / "loop.py").write_text("X = 1\n")
    (dep / "layout.py").write_text("OFFSET = 3\n")
    kernel = pkg / "__pycache__" / "loop.run-1.py311.nbi"
    guard(pkg, [dep])  # first sight: stamped
    kernel.write_text("cached")
    guard(pkg, [dep])  # nothing changed: kept
    assert kernel.exists()
    (dep / "layout.py").write_text("OFFSET = 4\n")
    guard(pkg, [dep])
    assert not kernel.exists()
    kernel.write_text("cached again")
    guard(pkg, [dep])
    assert kernel.exists()


def test_a_package_reached_through_a_link_keeps_its_kernels(tmp_path):
    """The scripts run a checkout through ``.import-names/`` (links named ``gpcemu_*`` to
    the folders): the same sources by another name are not a change, or every run by
    the other name would drop the other's kernels (a 50 s recompile, seen)."""
    pkg, dep = tmp_path / "loops", tmp_path / "layouts"
    for d in (pkg, dep):
        (d / "__pycache__").mkdir(parents=True)
    (pkg / "loop.py").write_text("X = 1\n")
    (dep / "layout.py").write_text("OFFSET = 3\n")
    names = tmp_path / "names"
    names.mkdir()
    (names / "gpcemu_loops").symlink_to(pkg)
    (names / "gpcemu_layouts").symlink_to(dep)
    kernel = pkg / "__pycache__" / "loop.run-1.py311.nbi"
    guard(pkg, [dep])
    kernel.write_text("cached")
    guard(names / "gpcemu_loops", [names / "gpcemu_layouts"])
    assert kernel.exists()
    guard(pkg, [dep])
    assert kernel.exists()


LOOP = """
from gpcemu_firmware.jit import kernel
from {layouts}.layout import OFFSET


@kernel()
def run(x):
    return x + OFFSET
"""
GUARDED = """
from pathlib import Path
from gpcemu_firmware.kernel_cache import guard
guard(Path(__file__).parent, [Path(__file__).parent.parent / "{layouts}"])
"""


def _run_kernel(tree, package: str, env: dict) -> int:
    code = f"import {package}.loop as m; print(m.run(1))"
    r = subprocess.run(
        [sys.executable, "-c", code],
        env={**env, "PYTHONPATH": f"{tree}{os.pathsep}{ROOT}"},
        capture_output=True,
        text=True,
        check=True,
    )
    return int(r.stdout)


@pytest.mark.parametrize("where", ["NUMBA_CACHE_DIR", "in the tree"])
def test_a_real_kernel_never_runs_stale_with_the_cache_users_set(tmp_path, where):
    """A real Numba kernel inlining another file's constant, cached where the user's
    environment puts it: after the constant changes, the guarded package runs the new
    value; the same package unguarded runs the stale one (the bug the guard exists for)."""
    tree = tmp_path / "src"
    env = {k: v for k, v in os.environ.items() if k not in ("NUMBA_CACHE_DIR", "XDG_CACHE_HOME")}
    env["XDG_CACHE_HOME"] = str(tmp_path / "xdg")  # the user-wide cache: this test's own
    if where == "NUMBA_CACHE_DIR":
        env["NUMBA_CACHE_DIR"] = str(tmp_path / "numba-cache")
        (tmp_path / "numba-cache").mkdir()
    for pkg, guarded in (("guarded", True), ("unguarded", False)):
        lay = f"{pkg}_layouts"
        (tree / lay).mkdir(parents=True)
        (tree / lay / "__init__.py").write_text("")
        (tree / lay / "layout.py").write_text("OFFSET = 3\n")
        (tree / pkg).mkdir()
        (tree / pkg / "__init__.py").write_text(GUARDED.format(layouts=lay) if guarded else "")
        (tree / pkg / "loop.py").write_text(LOOP.format(layouts=lay))
        assert _run_kernel(tree, pkg, env) == 4
        assert _run_kernel(tree, pkg, env) == 4  # now from the cache
        (tree / lay / "layout.py").write_text("OFFSET = 30\n")
    if where == "NUMBA_CACHE_DIR":
        assert any((tmp_path / "numba-cache").iterdir())  # the kernels were cached there
    assert _run_kernel(tree, "guarded", env) == 31
    assert _run_kernel(tree, "unguarded", env) == 4  # stale: what the guard prevents


def test_a_fresh_cache_dir_is_not_cleared_by_its_second_user(tmp_path):
    """``NUMBA_CACHE_DIR`` pointing at a folder that does not exist yet: the first process
    compiles and caches there, the second loads the same files (it does not take them
    for stale ones and compile everything again)."""
    tree = tmp_path / "src"
    env = {k: v for k, v in os.environ.items() if k not in ("NUMBA_CACHE_DIR", "XDG_CACHE_HOME")}
    env["XDG_CACHE_HOME"] = str(tmp_path / "xdg")
    cache = tmp_path / "not-yet" / "numba-cache"
    env["NUMBA_CACHE_DIR"] = str(cache)
    (tree / "fresh_layouts").mkdir(parents=True)
    (tree / "fresh_layouts" / "__init__.py").write_text("")
    (tree / "fresh_layouts" / "layout.py").write_text("OFFSET = 3\n")
    (tree / "fresh").mkdir()
    (tree / "fresh" / "__init__.py").write_text(GUARDED.format(layouts="fresh_layouts"))
    (tree / "fresh" / "loop.py").write_text(LOOP.format(layouts="fresh_layouts"))
    assert _run_kernel(tree, "fresh", env) == 4
    first = {f: f.stat().st_mtime_ns for f in cache.rglob("*.nb*")}
    assert first  # the kernel was cached there
    assert _run_kernel(tree, "fresh", env) == 4
    assert {f: f.stat().st_mtime_ns for f in cache.rglob("*.nb*")} == first
