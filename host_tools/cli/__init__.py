"""The ``gpcemu`` command line (:mod:`gpcemu.cli.app`).

Every bad input ends in one line on stderr, ``gpcemu: error: ...``, and exit code 2,
before any output file is written; an exception that still escapes a command is one
line, ``gpcemu: internal error: ...``, and exit code 70, never a traceback. Each
command's module declares its options (:mod:`gpcemu.cli.options`: type, range,
default and help from one table) and its ``run``; the heavy modules a command uses are
imported when it runs.

Signals from the first instant: this module imports nothing but the standard library's
``signal`` and ``sys``, and when it is the ``gpcemu`` program (the console script, or
``python -m gpcemu.cli``) its first lines install SIGINT and SIGTERM handlers that only
note the signal. A signal during the imports that follow (numpy, Numba, the emulator: the
first second) is then acted on as soon as they end: ``gpcemu: interrupted``, exit 130 or
143, nothing else on stderr.
"""

import os as _os
import signal as _signal
import sys as _sys

_pending: list[int] = []


def _note(signum, frame) -> None:
    _pending.append(signum)


ONE_BLAS_THREAD = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
"""What the ``gpcemu`` program asks of the BLAS before numpy loads, unless the environment
says otherwise: the design's linear algebra is a few 2x2 to 16x16 matrices, where a
thread pool only costs (two OpenBLAS threads made a design 10x slower on a loaded
machine). Set by the program alone, never by an import; a Dask worker, where numpy may
already be loaded, limits it with threadpoolctl
(``gpcemu.campaigns.rows.limit_blas_threads``)."""

_PROGRAM = _os.path.basename(_sys.argv[0]) in ("gpcemu", "-m")  # not an import
if _PROGRAM:
    _signal.signal(_signal.SIGINT, _note)
    _signal.signal(_signal.SIGTERM, _note)
    for _var, _value in ONE_BLAS_THREAD.items():
        _os.environ.setdefault(_var, _value)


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
