"""Every command the README shows is a command the suite runs.

The commands are read from the README itself: every line of its ``sh`` code blocks and
every inline code span that starts with ``gpcemu`` or ``make`` (a synopsis, with its
``[options]``, and a bare command name in prose are not commands). Each runs, in document
order, on a short configuration (a ``--duration``, ``--periods``, ``--trials``,
``--seconds``), with ``out/`` and ``DIR`` in a temporary folder; ``gpcemu`` in process,
``make`` as the user types it. Only the targets that CI itself runs around the suite
(``make run``, ``make test``, ``make lint``, ``make setup-tools``) and those that rewrite
the repository (``make golden``, ``make clean``) are not run here, each with its reason;
under CI the heavy commands it runs itself around the suite (``make targets``, the whole
``gpcemu paper``) are not run twice; a command another test runs as the README shows it
(``make bench``, whose figures ``test_bench.py`` checks) is left to it; a command shown
twice runs once; a command that
needs an absent toolchain is skipped naming it.
"""

from __future__ import annotations

import ast
import os
import re
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from gpcemu_testing import ROOT, make_bench_args, run_cli, run_make

pytestmark = [pytest.mark.toolchain, pytest.mark.processes]

NOT_HERE = {
    "make run": ".ci/run runs it before the suite",
    "make test": "the suite itself (.ci/run runs it)",
    "make test-fast": "the suite itself, without the slow tests",
    "make lint": ".ci/run runs it",
    "make setup": "the first make run creates the environment (.ci/run)",
    "make setup-tools": ".ci/run runs it (root, apt-get)",
    "make golden": "rewrites the golden vectors, deliberately only",
    "make clean": "removes the checkout's outputs and caches",
}
ELSEWHERE = {
    f"make {make_bench_args('OUT')[0]}": "tests/host_tools/experiments/test_bench.py runs "
    "it (make_bench_args) and checks its figures: the suite's one run of its heaviest command",
}
"""Commands the suite runs, as the README shows them, in the test that checks what they
give."""
IN_CI = {
    "make targets": ".ci/run runs it whole after the suite",
    "gpcemu paper --out out/paper": ".ci/run's make run runs it whole before the suite",
}
"""Heavy commands CI runs itself, around the suite: not run twice there (CI=true); a
developer's make test runs them."""
SHORT = {
    "simulate": [("--duration", "0.05")],
    "sweep": [("--workers", "0"), ("--duration", "0.05"), ("--no-progress",)],
    "tune": [("--trials", "2"), ("--workers", "0"), ("--duration", "0.05"), ("--no-progress",)],
    "bench": [
        ("--seconds", "0.05"),
        ("--repeats", "1"),
        ("--campaign-runs", "0"),
        ("--no-targets",),
    ],
    "hdl": [("--periods", "100")],
    "sil": [("--steps", "1000")],
}
"""What shortens each command; an option the command gives itself is kept as it is."""
MAKE_ARGS = {
    "targets": ("TARGETS_ARGS=--bundle proposed",),
}
NEEDS = {
    "--prove": ["frama-c"],
    "make targets": [
        "avr-gcc",
        "simavr",
        "arm-none-eabi-gcc",
        "qemu-system-arm",
        "frama-c",
        "cppcheck",
    ],
    "make -C DIR test": ["gcc"],
    "make -C out/c-float32 test": ["gcc"],
    "make -C DIR misra": ["cppcheck"],
    "make -C out/hdl test-vectors": ["iverilog", "verilator"],
    "make -C out/hdl": ["iverilog"],
}


def readme_commands(text: str) -> list[str]:
    """The commands of the README, in document order, continuation lines joined."""
    found = []
    for m in re.finditer(r"^```(\w*)\n(.*?)^```", text, re.S | re.M):
        if m.group(1) != "sh":
            continue
        body = m.group(2).replace("\\\n", " ")
        for line in body.splitlines():
            cmd = line.split("  #")[0].split(" # ")[0].strip()
            if cmd:
                found.append((m.start(), cmd))
    prose = re.sub(r"^```.*?^```", lambda m: " " * len(m.group(0)), text, flags=re.S | re.M)
    for m in re.finditer(r"`([^`]+)`", prose):
        cmd = " ".join(m.group(1).split())
        if re.match(r"(gpcemu|make) ", cmd):
            found.append((m.start(), cmd))
    return [c for _, c in sorted(found)]


def is_command(cmd: str) -> bool:
    """Not a synopsis (options in brackets), an elision or a bare command name."""
    if any(ch in cmd for ch in "[]{}|") or "..." in cmd:
        return False
    if not cmd.startswith(("gpcemu ", "make ")):
        return False  # a line of someone else's tool (the Dask recipe)
    return not re.fullmatch(r"gpcemu \w+", cmd)


COMMANDS = [c for c in readme_commands((ROOT / "README.md").read_text()) if is_command(c)]


def test_the_readme_shows_the_commands_this_test_runs():
    """The extraction itself: the main ones are found (an empty list would pass all)."""
    for expected in ("make run", "make targets", "make bench", "gpcemu codegen --out DIR"):
        assert expected in COMMANDS
    assert len(COMMANDS) >= 15
    assert set(ELSEWHERE) <= set(COMMANDS)  # what another test runs is a command shown


def _skip_reason(cmd: str) -> str | None:
    if cmd in NOT_HERE:
        return NOT_HERE[cmd]
    if cmd in ELSEWHERE:
        return ELSEWHERE[cmd]
    if os.environ.get("CI") == "true" and cmd in IN_CI:
        return IN_CI[cmd]
    words = cmd.split()
    if words[0] == "make" and "-C" not in words and f"make {words[-1]}" in NOT_HERE:
        return NOT_HERE[f"make {words[-1]}"]  # the same target with variables set
    for pattern, tools in NEEDS.items():
        if pattern in cmd:
            gone = [t for t in tools if shutil.which(t) is None]
            if gone:
                return f"needs {', '.join(gone)} (make setup-tools installs it)"
    return None


def _local(arg: str, tmp: Path) -> str:
    if arg == "DIR" or arg.startswith("out/") or arg == "out":
        return str(tmp / arg)
    if arg.startswith("configs/"):
        return str(ROOT / arg)
    return arg


def run_readme_command(cmd: str, tmp: Path) -> tuple[int, str]:
    """Run one README command (shortened, in ``tmp``): ``(exit code, output)``."""
    words = shlex.split(cmd)
    if words[0] == "gpcemu":
        args = [_local(a, tmp) for a in words[1:]]
        extra = [x for opt in SHORT.get(args[0], []) if opt[0] not in args for x in opt]
        if args[0] == "bench" and "--out" not in args:
            extra += ["--out", str(tmp / "out" / "bench")]
        r = run_cli(*args, *extra, cwd=tmp)
        return r.returncode, r.stdout[-3000:] + r.stderr[-3000:]
    args = [_local(a, tmp) for a in words[1:]]
    if args[:1] == ["-C"] and not Path(args[1]).exists():
        r = run_cli("codegen", "--out", args[1])  # the bundle the sentence is about
        assert r.returncode == 0, r.stderr
    target = args[-1]
    if target in MAKE_ARGS:
        args += [a.format(tmp=tmp) for a in MAKE_ARGS[target]]
    p = run_make(args)
    return p.returncode, p.stdout[-3000:] + p.stderr[-3000:]


@pytest.mark.slow
def test_every_readme_command_runs(tmp_path):
    ran, skipped = [], []
    for cmd in dict.fromkeys(COMMANDS):  # a command shown twice runs once
        why = _skip_reason(cmd)
        if why:
            skipped.append(f"{cmd}: {why}")
            continue
        rc, out = run_readme_command(cmd, tmp_path)
        assert rc == 0, f"README command `{cmd}` exited {rc}:\n{out}"
        ran.append(cmd)
    print("ran:", *ran, "skipped:", *skipped, sep="\n  ")
    assert len(ran) >= 10


def test_make_targets_fails_on_a_planted_exit_before_a_definition(tmp_path):
    """A ``sys.exit(main())`` placed before a definition the call needs (as it once
    was, before functions main called) is what the README test catches: planted in a
    copy of the targets module before ``main``'s own definition, run as ``python -m``
    would, it ends in a NameError, not a run."""
    why = _skip_reason("make targets")
    if why:
        pytest.skip(why)  # without the toolchains main returns before the planted call
    from gpcemu.targets import run as targets_run

    src = Path(targets_run.__file__).read_text()
    tail = '\n\nif __name__ == "__main__":\n    sys.exit(main())\n'
    assert src.endswith(tail)
    body = src[: -len(tail)]
    defs = [n for n in ast.parse(body).body if isinstance(n, ast.FunctionDef)]
    main = defs[[d.name for d in defs].index("main")]
    first = min([main.lineno, *(d.lineno for d in main.decorator_list)])
    lines = body.splitlines(keepends=True)
    planted = "".join(lines[: first - 1]) + tail.lstrip("\n") + "\n\n" + "".join(lines[first - 1 :])
    path = tmp_path / "planted_targets.py"
    path.write_text(planted)
    p = subprocess.run(
        [sys.executable, str(path), "--bundle", "proposed"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=600,
        env=dict(os.environ, PYTHONPATH=str(ROOT)),
    )
    assert p.returncode != 0 and "NameError" in p.stderr, p.stderr[-2000:]
