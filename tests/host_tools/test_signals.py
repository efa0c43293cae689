"""Signals from the first instant: SIGINT and SIGTERM sent to the real ``gpcemu`` program
at random instants from its start (the imports included, the run, the interpreter's
shutdown) give ``gpcemu: interrupted`` and 130 or 143 with nothing else on stderr, or, if
the command had already ended, its own complete output and exit 0.

One span is not gpcemu's: the interpreter's own start-up (CPython and its ``site``
module, about 20 ms here) runs before the first line of gpcemu's code, and a signal there
ends the process the way CPython does. The test measures that span on this machine (a
bare ``python -c pass``) and judges every instant after it.
"""

from __future__ import annotations

import json
import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from gpcemu_testing import run_cli

pytestmark = pytest.mark.processes

EXE = Path(sys.executable).parent / "gpcemu"
MESSAGES = {130: "gpcemu: interrupted", 143: "gpcemu: interrupted (terminated)"}


AT_ONCE = 4
"""Programs signalled side by side: each at its own instant after its own start (a try
is mostly waiting for its instant and for the imports: four at once take 21 s for the
60 tries here, two 34-46 s; the bare interpreter's start, measured four at once too, is
about 150 ms of the 1.5 s span, and about 8 of the 60 instants fall in it)."""


def _interpreter_start_s() -> float:
    """The longest a bare interpreter start takes here, :data:`AT_ONCE` starting
    together as the tries do (five rounds), plus 10 ms for the console script's own first
    lines."""
    spans = []
    for _ in range(5):
        started = [
            (time.perf_counter(), subprocess.Popen([sys.executable, "-c", "pass"]))
            for _ in range(AT_ONCE)
        ]
        for t0, p in started:
            assert p.wait(timeout=60) == 0
            spans.append(time.perf_counter() - t0)
    return max(spans) + 0.010


def _tries(plan: list[tuple[signal.Signals, float]]) -> list[tuple[int, str, str]]:
    """``(signal, instant)`` pairs, each sent to a program of its own started together:
    ``(exit code, stdout, stderr)`` of each."""
    started = []
    for _ in plan:
        p = subprocess.Popen(
            [str(EXE), "simulate", "--duration", "86400"],  # a simulated day: about a minute
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        started.append((time.perf_counter(), p))
    for k in sorted(range(len(plan)), key=lambda k: plan[k][1]):
        t0, p = started[k]
        time.sleep(max(0.0, t0 + plan[k][1] - time.perf_counter()))
        p.send_signal(plan[k][0])
    out = []
    for _, p in started:
        o, e = p.communicate(timeout=120)
        out.append((p.returncode, o, e))
    return out


def _judge(sig: int, rc: int, out: str, err: str) -> str:
    if rc == 0:  # ended before the signal: its whole report, nothing on stderr
        assert err == "" and "code_peak" in out, (rc, out, err)
        return "finished"
    code = 130 if sig == signal.SIGINT else 143
    if not (rc == code and err == MESSAGES[code] + "\n"):  # stderr whole: a crash's stack
        pytest.fail(f"{signal.Signals(sig).name}: exit {rc}, stderr:\n{err}", pytrace=False)
    return "interrupted"


def _warm() -> None:
    """One run of the simulate path to its end, so that the tries start from a warm
    Numba cache: a try signalled inside Numba's compiler waits for the kernel, and on a
    fresh clone :data:`AT_ONCE` tries compiled the emulated loop side by side (tens of
    seconds each, on two cores), every batch until one of them had written it."""
    r = subprocess.run([str(EXE), "simulate", "--duration", "0.1", "--json"], capture_output=True)
    assert r.returncode == 0, r.stderr


def _run(tries: int, seed: int) -> dict:
    if not EXE.exists():
        pytest.skip(f"no console script at {EXE} (make setup installs it)")
    _warm()
    window = _interpreter_start_s()
    rng = random.Random(seed)
    seen = {"interrupted": 0, "finished": 0, "in the interpreter's start": 0}
    plan = [((signal.SIGINT, signal.SIGTERM)[i % 2], rng.uniform(0.0, 1.5)) for i in range(tries)]
    for at in range(0, tries, AT_ONCE):
        batch = plan[at : at + AT_ONCE]
        for (sig, after), (rc, out, err) in zip(batch, _tries(batch)):
            if after < window:
                seen["in the interpreter's start"] += 1
                continue
            seen[_judge(sig, rc, out, err)] += 1
    print(f"signals: {seen} (interpreter start {1e3 * window:.0f} ms)")
    # a simulated day takes about a minute: a run that finished lost its signal (one
    # whose exception Python swallowed in a finaliser, and nothing acted on it)
    assert seen["finished"] == 0 and seen["interrupted"] >= tries // 4, seen
    return seen


def test_signals_at_random_instants_fast():
    _run(8, 1)


@pytest.mark.slow
def test_signals_at_random_instants_from_the_start():
    _run(60, 20261214)


CAMPAIGNS = {
    "sweep": ["sweep", "--grid", "controller.p=3:12:10", "--seeds", "1000", "--duration", "2.0"],
    "tune": ["tune", "--trials", "2000", "--duration", "0.3"],
}


def _group_try(args: list[str], out: Path, sig: int, after_s: float):
    """``args`` on 2 workers in a process group of its own, ``sig`` sent to the whole
    group (what a terminal's Ctrl-C does) after ``after_s``."""
    import os

    p = subprocess.Popen(
        [str(EXE), *args, "--workers", "2", "--no-progress", "--fresh", "--out", str(out)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )
    time.sleep(after_s)
    os.killpg(p.pid, sig)
    _, err = p.communicate(timeout=120)
    alive = True
    deadline = time.monotonic() + 5.0  # multiprocessing's resource tracker ends on EOF
    while alive and time.monotonic() < deadline:
        try:  # every process of the group has ended with it
            os.killpg(p.pid, 0)
            time.sleep(0.1)
        except ProcessLookupError:
            alive = False
    return p.returncode, err, alive


@pytest.mark.slow
@pytest.mark.parametrize("command", list(CAMPAIGNS))
def test_a_signal_to_the_process_group_of_a_campaign_is_one_line(tmp_path, command):
    """The cluster's workers start with the group's signals held back, so only gpcemu
    sees them; it stops its workers silently and says one line. Instants spread over the
    start, the first row, the cluster's start and the runs."""
    if not EXE.exists():
        pytest.skip(f"no console script at {EXE} (make setup installs it)")
    for i, after in enumerate((1.5, 3.5, 6.0)):
        sig = (signal.SIGINT, signal.SIGTERM)[i % 2]
        rc, err, alive = _group_try(CAMPAIGNS[command], tmp_path / "o", sig, after)
        code = 130 if sig == signal.SIGINT else 143
        assert rc == code and err == MESSAGES[code] + "\n", (after, rc, err[:3000])
        assert not alive, f"a process of the group outlived gpcemu ({after} s)"


def _as_a_command(monkeypatch, body) -> tuple[int, str]:
    """``(exit code, stderr)`` of ``gpcemu simulate`` run in process with ``body(args)``
    as the command (the CLI's handlers, hooks and exit codes are real)."""
    import gpcemu.cli.app as app

    monkeypatch.setattr(app, "_run", body)
    res = run_cli("simulate")
    return res.returncode, res.stderr


@pytest.mark.parametrize("sig, rc", [(signal.SIGTERM, 143), (signal.SIGINT, 130)])
def test_an_interrupt_a_library_turned_into_its_own_error_is_still_one(monkeypatch, sig, rc):
    """matplotlib's C code reports an interrupt raised while it converts a rectangle as
    ``ValueError: Invalid bounding box`` (a resumed tune met it at a random instant, exit
    70). The signal, the handler and matplotlib are real; the command is one plot call,
    the signal sent from inside the conversion."""
    import numpy as np
    from matplotlib import _path
    from matplotlib.path import Path as MplPath

    class CutShort:
        def __array__(self, dtype=None, copy=None):
            os.kill(os.getpid(), sig)
            return np.zeros((2, 2))

    def plot(args) -> int:
        clip = _path.clip_path_to_rect  # pyright: ignore[reportAttributeAccessIssue]
        clip(MplPath(np.array([[0.0, 0.0], [1.0, 1.0]])), CutShort(), True)
        return 0

    code, err = _as_a_command(monkeypatch, plot)
    assert (code, err.strip()) == (rc, MESSAGES[rc])


@pytest.mark.parametrize("sig, rc", [(signal.SIGTERM, 143), (signal.SIGINT, 130)])
def test_what_an_interrupt_breaks_in_a_finaliser_is_not_printed(monkeypatch, sig, rc):
    """A signal that cuts an ``__init__`` short leaves an object whose ``__del__`` fails
    (llvmlite's ``OutputString`` has no ``_ptr``: "Exception ignored in ..." before
    gpcemu's line, a fresh clone's random-instant test, 2026-12-20). The signal and the
    handler are real; the object is the pattern itself."""

    class CutShort:
        def __init__(self):
            os.kill(os.getpid(), sig)  # the handler raises here: _ptr is never set
            self._ptr = 0

        def __del__(self):
            self.close()

        def close(self):
            if self._ptr is not None:
                self._ptr = None

    def command(args) -> int:
        CutShort()
        return 0

    assert _as_a_command(monkeypatch, command) == (rc, MESSAGES[rc] + "\n")


@pytest.mark.parametrize("sig, rc", [(signal.SIGTERM, 143), (signal.SIGINT, 130)])
def test_a_signal_inside_numbas_compiler_waits_for_the_kernel(monkeypatch, sig, rc):
    """An interrupt raised while Numba compiles or loads a kernel leaves llvmlite's
    objects half made (a finaliser failing, a segmentation fault at exit on a fresh
    clone): the handler lets the compiler finish and raises as it leaves its lock. The
    signal arrives while the kernel is being typed (inside the lock); the kernel then
    exists whole, and the command is one line."""
    from numba.extending import overload

    from gpcemu_firmware.jit import kernel

    def marker() -> int:
        return 1

    @overload(marker)
    def _typed():
        os.kill(os.getpid(), sig)  # typing time: the compiler lock is held
        sum(range(1000))  # bytecodes at which Python runs the handler
        return lambda: 1

    @kernel(cache=False)
    def compiled():
        return marker()

    def command(args) -> int:
        compiled()
        return 0

    assert _as_a_command(monkeypatch, command) == (rc, MESSAGES[rc] + "\n")
    assert len(compiled.overloads) == 1  # compiled whole, then interrupted


@pytest.mark.parametrize("sig, rc", [(signal.SIGTERM, 143), (signal.SIGINT, 130)])
def test_a_command_interrupted_in_process_leaves_the_next_call_alone(
    monkeypatch, tmp_path, sig, rc
):
    """The signal that ended one command is that command's: the library called next in
    the same process (a notebook, a test worker) writes its folder (it raised the old
    KeyboardInterrupt or Terminated at its first check)."""
    import gpcemu.cli.app as app
    from gpcemu import api

    def interrupted(args) -> int:
        os.kill(os.getpid(), sig)
        return 0

    monkeypatch.setattr(app, "_run", interrupted)
    assert run_cli("simulate").returncode == rc
    monkeypatch.undo()
    info = api.codegen(api.config(), str(tmp_path / "c"))
    assert (tmp_path / "c" / "gpc_ctrl.c").is_file() and info["vectors"] > 0


def test_a_crash_in_native_code_shows_where_the_program_was():
    """A fault no handler can turn into one line (a segmentation fault in native code)
    prints the Python stack of every thread on stderr: the evidence a report needs."""
    if not EXE.exists():
        pytest.skip(f"no console script at {EXE} (make setup installs it)")
    p = subprocess.Popen(
        [str(EXE), "simulate", "--duration", "86400"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    time.sleep(2.0)
    p.send_signal(signal.SIGSEGV)
    _, err = p.communicate(timeout=120)
    assert p.returncode == -signal.SIGSEGV, (p.returncode, err)
    assert "Fatal Python error: Segmentation fault" in err and 'File "' in err, err


def test_a_signal_during_each_import_a_compiled_module_makes_is_one_line():
    """C code that loads a module and gets an exception may print it itself
    (``PyErr_Print``: Numba's dispatcher loading its device arrays printed the traceback
    of the Terminated a SIGTERM raised there, then gpcemu's line; a resumed tune met it at
    a random instant). Every import a compiled module's initialisation makes during a
    command (found by an audit hook, the generator of the cases) gets a signal of its
    own, in a real ``gpcemu`` process: one line, 130 or 143, each time."""
    helper = str(Path(__file__).with_name("signal_at_import.py"))
    args = ["simulate", "--duration", "1"]
    # the first run may compile kernels (a cold cache: more imports); the scan and the
    # signalled runs all load them
    warm = subprocess.run([sys.executable, "-m", "gpcemu.cli", *args], capture_output=True)
    assert warm.returncode == 0, warm.stderr
    scan = subprocess.run([sys.executable, helper, "scan", *args], capture_output=True, text=True)
    assert scan.returncode == 0, scan.stderr
    modules = json.loads(scan.stderr.splitlines()[-1])
    assert len(set(modules)) >= 5, modules  # numpy's, SciPy's and Numba's modules at least
    assert "numba._devicearray" in modules, modules  # the import that printed a traceback
    plan = [
        (m, (signal.SIGTERM, signal.SIGINT)[i % 2]) for i, m in enumerate(dict.fromkeys(modules))
    ]
    for at in range(0, len(plan), AT_ONCE):
        started = [
            (
                module,
                sig,
                subprocess.Popen(
                    [sys.executable, helper, f"{module}:{int(sig)}", *args],
                    stdout=subprocess.DEVNULL,
                    stderr=subprocess.PIPE,
                    text=True,
                ),
            )
            for module, sig in plan[at : at + AT_ONCE]
        ]
        for module, sig, p in started:
            _, err = p.communicate(timeout=120)
            code = 130 if sig == signal.SIGINT else 143
            assert (p.returncode, err) == (code, MESSAGES[code] + "\n"), (module, sig.name, err)
