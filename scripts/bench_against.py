"""The loop and the start-up of two commits of gpcemu, timed side by side in one run.

    python scripts/bench_against.py OLD [NEW] [--repeats N] [--duration S] [--work DIR]

``OLD`` and ``NEW`` are commits (``NEW`` by default ``HEAD``) or ``.``, this checkout
as it is. Each commit is checked out as a git worktree and run from there with this
environment's Python, as ``scripts/compare_outputs.py`` runs them; the two commits
alternately, one repeat of each figure of the old, then of the new:

* start-up: a fresh ``gpcemu --help`` and ``gpcemu simulate --duration 1 --json``
  process (the Q-format firmware on the emulated plant and the square wave, the bench's
  yardstick run; each commit's Numba cache filled by an untimed run first);
* the run: in a fresh process of the commit, its own ``resolve`` and ``simulate`` (the
  import names of the commit: ``gpcemu.core`` or, before them, ``host_tools``) on the
  same configuration over ``S`` simulated seconds (at most 600: held in memory in every
  commit), once untimed, then timed ``--inner`` times, the least kept: the loop with
  its set-up and metrics, without the start-up; on the default configuration and on
  ``configs/hardware.toml`` (the dead band).

It prints, per figure, each commit's min and median over the repeats and their ratio,
new / old for a start-up, old / new ("times as fast") for a run. Exit code 0; 2: bad
use. Benchmarks report, they do not pass or fail: read the ratio, not a verdict.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from compare_outputs import gpcemu_wall_s, launch, trees

DEAD_BAND = "configs/hardware.toml"
"""The dead-band configuration, by the path every commit has it under."""
FLAGS = {"sim.controller": "fixed", "sim.plant": "emulated", "scenario.name": "square"}
"""The run every figure is of: the Q-format firmware, the emulated plant, the square wave."""
RUN = """
import json, sys, time
if sys.argv[4] == "gpcemu":
    from gpcemu.core.config import resolve
    from gpcemu.core.simulate import simulate
else:  # a commit from before the import names carried the project's
    from host_tools.config import resolve
    from host_tools.simulate import simulate
assert sys.modules[simulate.__module__].__file__.startswith(sys.argv[5]), "not the commit's"
flags = json.loads(sys.argv[1])
cfg = resolve(config_file=sys.argv[2] or None, flags=flags)
simulate(cfg)
best = float("inf")
for _ in range(int(sys.argv[3])):
    t0 = time.perf_counter()
    simulate(cfg)
    best = min(best, time.perf_counter() - t0)
print(best)
"""


def start_commands() -> dict[str, list[str]]:
    """The start-up figures' commands, by label."""
    sim = ["simulate", "--json", "--plant", "emulated", "--scenario", "square"]
    return {
        "gpcemu --help (s)": ["--help"],
        "simulate --duration 1 --json (s)": [*sim, "--controller", "fixed", "--duration", "1"],
    }


def run_s(tree: Path, duration_s: float, config_file: str, inner: int) -> float:
    """The least in-process time of ``tree``'s simulate over ``duration_s``."""
    path, cli = launch(tree)
    flags = json.dumps({**FLAGS, "scenario.duration_s": duration_s})
    root = cli.split(".")[0]  # the commit's own names (the environment may hold others)
    r = subprocess.run(
        [sys.executable, "-c", RUN, flags, config_file, str(inner), root, str(tree)],
        cwd=tree,
        env={**os.environ, "PYTHONPATH": path},
        capture_output=True,
        text=True,
    )
    if r.returncode != 0:
        raise SystemExit(f"bench_against: {tree.name}: the run failed: {r.stderr[-2000:]}")
    return float(r.stdout.split()[-1])


def _mm(xs: list[float]) -> tuple[float, float]:
    return min(xs), statistics.median(xs)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("old")
    ap.add_argument("new", nargs="?", default="HEAD")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--duration", type=float, default=600.0, help="simulated s of a run")
    ap.add_argument("--inner", type=int, default=3, help="timed runs in each process")
    ap.add_argument("--work", help="where the worktrees go (default: a temporary folder)")
    a = ap.parse_args(argv)
    if a.repeats < 1 or a.inner < 1 or not 1.0 <= a.duration <= 600.0:
        ap.error("--repeats and --inner at least 1, --duration from 1 to 600 s")
    repo = Path(__file__).resolve().parents[1]
    with trees(repo, [a.old, a.new], a.work, "gpcemu-against-") as (_, tree_of):
        return _bench(a, {"old": tree_of[a.old], "new": tree_of[a.new]})


def _bench(a: argparse.Namespace, trees: dict[str, Path]) -> int:
    starts = start_commands()
    for tree in set(trees.values()):  # each commit's kernels compiled into its cache
        gpcemu_wall_s(tree, starts["simulate --duration 1 --json (s)"])
        gpcemu_wall_s(tree, [*starts["simulate --duration 1 --json (s)"], "--config", DEAD_BAND])
    runs = {"run, default (s)": "", "run, dead band (s)": DEAD_BAND}
    times: dict[str, dict[str, list[float]]] = {
        side: {k: [] for k in (*starts, *runs)} for side in trees
    }
    for _ in range(a.repeats):
        for side, tree in trees.items():  # alternately: the same machine for both
            for label, args in starts.items():
                times[side][label].append(gpcemu_wall_s(tree, args))
            for label, config_file in runs.items():
                times[side][label].append(run_s(tree, a.duration, config_file, a.inner))
    rev = {side: subprocess.run(["git", "-C", str(t), "rev-parse", "--short", "HEAD"],
                                capture_output=True, text=True).stdout.strip()
           for side, t in trees.items()}  # fmt: skip
    label = {
        side: f"{r} ({rev[side]}{', this checkout' if r == '.' else ''})"
        for side, r in (("old", a.old), ("new", a.new))
    }
    print(
        f"gpcemu against {label['old']}: new {label['new']}, {a.repeats} repeats, runs of "
        f"{a.duration:g} simulated s (the least of {a.inner} in each process)"
    )
    print(f"{'':36} {'old min / median':>18} {'new min / median':>18}   ratio min / median")
    for name in times["old"]:
        o, n = _mm(times["old"][name]), _mm(times["new"][name])
        if name.startswith("run"):  # a speed: old time over new time
            ratio = f"{o[0] / n[0]:.2f} / {o[1] / n[1]:.2f} times as fast"
        else:
            ratio = f"{n[0] / o[0]:.2f} / {n[1] / o[1]:.2f} of the old"
        print(
            f"{name:36} {o[0]:8.3f} / {o[1]:7.3f} {n[0]:8.3f} / {n[1]:7.3f}   {ratio}", flush=True
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
