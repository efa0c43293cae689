"""The ``gpcemu`` command line (:mod:`gpcemu.cli.app`).

Every bad input ends in one line on stderr, ``gpcemu: error: ...``, and exit code 2,
before any output file is written; an exception that still escapes a command is one
line, ``gpcemu: internal error: ...``, and exit code 70, never a traceback. Each
command's module declares its options (:mod:`gpcemu.cli.options`: type, range,
default and help from one table) and its ``run``; the heavy modules a command uses are
imported when it runs.

Signals from the first instant: the package's first code (:mod:`gpcemu.program`), when
this process is the ``gpcemu`` program, installs SIGINT and SIGTERM handlers that only
note the signal. A signal during the imports that follow (numpy, Numba, the emulator: the
first second) is then acted on as soon as they end: ``gpcemu: interrupted``, exit 130 or
143, nothing else on stderr.
"""

import signal as _signal
import sys as _sys

from gpcemu.program import IS_PROGRAM as _PROGRAM
from gpcemu.program import ONE_BLAS_THREAD
from gpcemu.program import pending as _pending

__all__ = ["ONE_BLAS_THREAD", "main"]


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``gpcemu`` console script (see the module text). As the program,
    once the command has ended (its line printed, its exit code known) a signal no longer
    changes the outcome: it is held back while the interpreter shuts down. The imports
    compile kernels and write Numba's cache: a write refused there is one line too."""
    from gpcemu.output.errors import write_refusal

    try:
        from gpcemu.cli import app
    except OSError as exc:
        line = write_refusal(exc)
        if line is None:
            raise
        print(line, file=_sys.stderr)
        return 2
    rc = app.main(argv, pending=_pending)
    if _PROGRAM:
        _signal.pthread_sigmask(_signal.SIG_BLOCK, {_signal.SIGINT, _signal.SIGTERM})
    return rc
