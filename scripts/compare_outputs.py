"""Byte for byte: what two commits of gpcemu give a user, compared, and timed side by side.

    python scripts/compare_outputs.py OLD NEW [--paper] [--c-text] [--work DIR]

Each commit is checked out as a git worktree and run from there with this environment's
Python: ``PYTHONPATH`` puts the commit's import names first (its ``.import-names/``
links, ``gpcemu.cli``; a commit from before the names carried the project's, its
worktree itself, ``host_tools.cli``). For every preset x {fixed, float32} x
{clamp, qp} it writes the C bundle (``gpcemu codegen``) and the closed loop of every
scenario (``gpcemu simulate --out``), and with ``--paper`` the paper's experiments
(``gpcemu paper``); then it compares each bundle's ``vectors.txt``, each trace
``traces/*.npy`` (with ``--c-text`` every other file of each bundle too: the C, its
headers, its kit and tests, all but the manifest) and, with ``--paper``, every figure
of ``paper.json`` (the metrics and configurations of every run; wall times apart). It
prints one line per artefact that differs, a summary, and the wall time of every command
of both commits (run alternately, one after the other, so that both see the same
machine), as min and median. Exit code 0: every artefact the same; 1: some differ; 2:
bad use.

A refactor changes no output: this is the check a reviewer reruns on any two commits.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from contextlib import contextmanager
from pathlib import Path

PRESETS = ("conventional", "eps1.7", "proposed")
ARITHMETICS = ("fixed", "float32")
LAWS = {
    "clamp": [],
    "qp": ["--set", "controller.constraints='qp'", "--set", "controller.envelope='step'"],
}
SCENARIOS = ("step", "square", "rocking")
TIMING_KEYS = ("wall", "time_s", "_s_wall", "elapsed")

MANIFEST = ".gpcemu-manifest.json"
"""A bundle's manifest: it records the command line, so it is not compared."""


def worktree(repo: Path, rev: str, where: Path) -> Path:
    sha = subprocess.run(
        ["git", "-C", str(repo), "rev-parse", "--verify", f"{rev}^{{commit}}"],
        capture_output=True,
        text=True,
    )
    if sha.returncode != 0:
        raise SystemExit(f"compare_outputs: '{rev}' is not a commit of {repo}")
    d = where / sha.stdout.strip()[:12]
    if not d.exists():
        subprocess.run(
            ["git", "-C", str(repo), "worktree", "add", "--detach", "-q", str(d), rev],
            check=True,
        )
    return d


@contextmanager
def trees(repo: Path, revs: list[str], work: str | None, prefix: str):
    """``(folder, {rev: tree})``: a worktree of each commit (``.``: the checkout itself)
    under ``work``, kept, or under a temporary folder that goes on the way out, its
    worktrees unregistered from the repository with it."""
    base = Path(work) if work else Path(tempfile.mkdtemp(prefix=prefix))
    made: dict[str, Path] = {}
    try:
        for rev in revs:
            made[rev] = repo if rev == "." else worktree(repo, rev, base / "trees")
        yield base, made
    finally:
        if work is None:
            for tree in set(made.values()) - {repo}:
                subprocess.run(["git", "-C", str(repo), "worktree", "remove", "--force",
                                str(tree)], capture_output=True)  # fmt: skip
            shutil.rmtree(base, ignore_errors=True)


def launch(tree: Path) -> tuple[str, str]:
    """``(PYTHONPATH, CLI module)`` that run ``tree``'s own sources."""
    names = tree / ".import-names"
    if names.is_dir():
        return str(names), "gpcemu.cli"
    return str(tree), "host_tools.cli"


def gpcemu_wall_s(tree: Path, args: list[str]) -> float:
    """Run ``gpcemu ARGS`` from ``tree``'s sources; its wall time."""
    path, cli = launch(tree)
    env = {**os.environ, "PYTHONPATH": path}
    t0 = time.perf_counter()
    r = subprocess.run(
        [sys.executable, "-m", cli, *args],
        cwd=tree,
        env=env,
        capture_output=True,
        text=True,
    )
    took = time.perf_counter() - t0
    if r.returncode != 0:
        raise SystemExit(f"compare_outputs: {tree.name}: gpcemu {' '.join(args)}: {r.stderr}")
    return took


def _jobs(out: Path, paper: bool) -> list[tuple[str, list[str]]]:
    jobs = []
    for preset in PRESETS:
        for arith in ARITHMETICS:
            for law, sets in LAWS.items():
                name = f"{preset}-{arith}-{law}"
                base = ["--preset", preset, *sets]
                jobs.append(
                    (
                        f"c/{name}",
                        ["codegen", *base, "--controller", arith, "--out", str(out / "c" / name)],
                    )
                )
                for sc in SCENARIOS:
                    run = out / "run" / f"{name}-{sc}"
                    jobs.append(
                        (
                            f"run/{name}-{sc}",
                            ["simulate", *base, "--controller", arith, "--scenario", sc,
                             "--out", str(run)],
                        )
                    )  # fmt: skip
    if paper:
        jobs.append(("paper", ["paper", "--out", str(out / "paper")]))
    return jobs


def _figures(obj, drop=TIMING_KEYS):
    """``paper.json`` without its wall times."""
    if isinstance(obj, dict):
        return {k: _figures(v) for k, v in obj.items() if not any(d in k for d in drop)}
    if isinstance(obj, list):
        return [_figures(v) for v in obj]
    return obj


def _artefacts(out: Path, c_text: bool = False) -> dict[str, bytes]:
    found = {}
    for f in sorted((out / "c").glob("*/vectors.txt")):
        found[str(f.relative_to(out))] = f.read_bytes()
    if c_text:  # every other file of each bundle but its manifest (it names the command)
        for f in sorted((out / "c").glob("*/**/*")):
            rel = str(f.relative_to(out))
            if f.is_file() and f.name != MANIFEST and rel not in found:
                found["text/" + rel] = f.read_bytes()
    for f in sorted((out / "run").glob("*/traces/*.npy")):
        found[str(f.relative_to(out))] = f.read_bytes()
    pj = out / "paper" / "paper.json"
    if pj.exists():
        found["paper/paper.json"] = json.dumps(
            _figures(json.loads(pj.read_text())), sort_keys=True
        ).encode()
    return found


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("old")
    ap.add_argument("new")
    ap.add_argument("--paper", action="store_true", help="also the paper's experiments")
    ap.add_argument(
        "--c-text",
        action="store_true",
        help="also every other file of each bundle (the C text, its tests; a refactor of "
        "the generator's code changes none)",
    )
    ap.add_argument("--work", help="where the worktrees and outputs go (default: a temporary)")
    a = ap.parse_args(argv)
    repo = Path(__file__).resolve().parents[1]
    with trees(repo, [a.old, a.new], a.work, "gpcemu-compare-") as (work, tree_of):
        return _compare(a, work, tree_of)


def _compare(a: argparse.Namespace, work: Path, trees: dict[str, Path]) -> int:
    outs = {rev: work / "out" / trees[rev].name for rev in trees}
    times: dict[str, dict[str, float]] = {rev: {} for rev in trees}
    for label, args in _jobs(Path("OUT"), a.paper):
        for rev in trees:  # alternately: both commits on the same machine state
            real = [x.replace("OUT", str(outs[rev])) if x.startswith("OUT") else x for x in args]
            times[rev][label] = gpcemu_wall_s(trees[rev], real)
    old, new = (_artefacts(outs[r], a.c_text) for r in (a.old, a.new))
    differ = sorted(k for k in old.keys() | new.keys() if old.get(k) != new.get(k))
    n_text = sum(k.startswith("text/") for k in old)
    texts = f", {n_text} other bundle files" if a.c_text else ""
    for k in differ:
        print(f"DIFFERS: {k}" + ("" if k in old and k in new else " (only in one)"))
    print(
        f"{len(old.keys() | new.keys())} artefacts ({sum(k.startswith('c/') for k in old)} "
        f"vectors.txt, {sum(k.startswith('run/') for k in old)} traces{texts}"
        f"{', paper.json' if a.paper else ''}): {len(differ)} differ between "
        f"{a.old} ({trees[a.old].name}) and {a.new} ({trees[a.new].name})"
    )
    for kind in ("c/", "run/", "paper"):
        pairs = [(times[a.old][k], times[a.new][k]) for k in times[a.old] if k.startswith(kind)]
        if pairs:
            ratios = [n / o for o, n in pairs]
            print(
                f"wall time {kind.rstrip('/')}: new / old min {min(ratios):.3f}, median "
                f"{statistics.median(ratios):.3f} over {len(pairs)} commands "
                f"(old {sum(o for o, _ in pairs):.1f} s, new {sum(n for _, n in pairs):.1f} s)"
            )
    return 1 if differ else 0


if __name__ == "__main__":
    sys.exit(main())
