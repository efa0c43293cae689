"""The command's interrupts: SIGINT and SIGTERM remembered and raised where the program
is (:func:`on_signal`, the CLI's handler), so that outputs unwind as on Ctrl-C; a long
loop asks between its steps (:func:`check_signals`); an output folder is not put in place
after a signal even if its exception was swallowed (:func:`signalled`,
:func:`gpcemu.output.folders.output_folder`)."""

from __future__ import annotations

import signal
import sys


class Terminated(BaseException):
    """SIGTERM, raised where the command is, so that its outputs unwind like on Ctrl-C."""


_signalled: list[int] = []


def on_signal(signum, frame):
    """The CLI's handler of SIGINT and SIGTERM: remember the signal, then raise where the
    program is. Python swallows an exception raised inside a finaliser or a weakref
    callback ("Exception ignored in ..."); the memory makes :func:`output_folder` refuse
    to put the output in place all the same. Inside Numba's compiler (a kernel compiled
    or loaded), the raise waits until the compiler leaves its lock
    (:func:`gpcemu_firmware.jit.defer`): llvmlite's objects are never left half made."""
    _signalled.append(signum)
    # later signals wait (blocked) until the command has unwound: the unwinding, its
    # clean-up and its one line are never cut short by a second Ctrl-C
    signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT, signal.SIGTERM})
    jit = sys.modules.get("gpcemu_firmware.jit")  # loaded with the first kernel, if any
    if jit is not None and jit.defer(check_signals):
        return  # inside Numba's compiler: raised as it leaves, the kernel whole
    check_signals()


def forget_signals() -> None:
    """Start a command with no signal remembered."""
    _signalled.clear()


def signalled() -> int | None:
    """The first signal the command received, if any (whatever exception it raised)."""
    return _signalled[0] if _signalled else None


def check_signals() -> None:
    """Raise the interrupt of a signal the command received, if any: a long loop calls
    it between its steps, so a signal whose exception Python swallowed (raised inside a
    finaliser) still ends the command there. Nothing when no CLI handler noted one (the
    library's own use)."""
    if _signalled:
        raise KeyboardInterrupt if _signalled[0] == signal.SIGINT else Terminated
