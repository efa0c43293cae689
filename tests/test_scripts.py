"""The reviewer's scripts in ``scripts/`` run: ``bench_against.py`` times this checkout
against itself (warm caches: the figures and their ratios, not a worktree's cold
compile), and the worktree a commit is run from is made and runs ``gpcemu``."""

from __future__ import annotations

import re
import shutil
import subprocess
import sys

import pytest

from gpcemu_testing import ROOT

pytestmark = [
    pytest.mark.processes,
    pytest.mark.skipif(
        shutil.which("git") is None or not (ROOT / ".git").exists(), reason="needs a git checkout"
    ),
]
sys.path.insert(0, str(ROOT / "scripts"))


def test_bench_against_times_both_sides_and_prints_every_figure():
    r = subprocess.run(
        [sys.executable, str(ROOT / "scripts" / "bench_against.py"), ".", "."]
        + ["--repeats", "1", "--duration", "1", "--inner", "1"],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    assert lines[0].startswith("gpcemu against . (") and "this checkout" in lines[0]
    figures = [ln for ln in lines if re.search(r"(of the old|times as fast)$", ln)]
    assert [ln.split("  ")[0] for ln in figures] == [
        "gpcemu --help (s)",
        "simulate --duration 1 --json (s)",
        "run, default (s)",
        "run, dead band (s)",
    ], r.stdout


def test_a_commit_is_run_from_a_worktree_of_its_own(tmp_path):
    from compare_outputs import gpcemu_wall_s, worktree

    tree = worktree(ROOT, "HEAD", tmp_path)
    try:
        head = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "HEAD"], capture_output=True,
                              text=True).stdout.strip()  # fmt: skip
        assert tree.name == head[:12] and (tree / "host_tools" / "cli").is_dir()
        assert gpcemu_wall_s(tree, ["--help"]) > 0.0  # its own sources, no kernel compiled
    finally:
        subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(tree)])


def test_compile_times_runs_the_command_and_counts_its_kernels():
    """With the cache as it is (warm here): the command runs and its kernels are counted
    (each one loaded goes through Numba's compile, so the count is never 0)."""
    r = subprocess.run(
        [sys.executable, str(ROOT / "scripts" / "compile_times.py"), "--"]
        + ["simulate", "--duration", "0.01", "--json"],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert r.returncode == 0, r.stderr
    last = r.stdout.splitlines()[-1]
    m = re.fullmatch(
        r"gpcemu simulate .*: (\d+) kernels compiled or loaded .*, [\d.]+ s in all", last
    )
    assert m and int(m.group(1)) > 0, r.stdout


def test_the_bundle_files_are_compared_when_asked_all_but_the_manifest(tmp_path):
    from compare_outputs import MANIFEST, _artefacts

    b = tmp_path / "c" / "proposed-fixed-clamp"
    (b / "tests").mkdir(parents=True)
    for rel in ("vectors.txt", "gpc_ctrl.c", "tests/test_vectors.c", MANIFEST):
        (b / rel).write_text(rel)
    assert set(_artefacts(tmp_path)) == {"c/proposed-fixed-clamp/vectors.txt"}
    assert set(_artefacts(tmp_path, c_text=True)) == {
        "c/proposed-fixed-clamp/vectors.txt",
        "text/c/proposed-fixed-clamp/gpc_ctrl.c",
        "text/c/proposed-fixed-clamp/tests/test_vectors.c",
    }
