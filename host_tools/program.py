"""Where the ``gpcemu`` program takes its process: the first code of the package.

When this process is the ``gpcemu`` program (the console script, or ``python -m
gpcemu.cli``), :func:`start` installs SIGINT and SIGTERM handlers that only note the
signal, and asks the BLAS for one thread, before anything else of gpcemu runs (the
kernel-cache guard, numpy, Numba, the emulator: the first second). A signal during that
time is then acted on as soon as the command can (:mod:`gpcemu.cli`): ``gpcemu:
interrupted``, exit 130 or 143, nothing else on stderr. Imported as a library it does
nothing: the importer's process is its own.
"""

import faulthandler as _faulthandler
import os as _os
import signal as _signal
import sys as _sys

pending: list[int] = []
"""The signals that arrived before the command could act on them."""

ONE_BLAS_THREAD = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
"""What the ``gpcemu`` program asks of the BLAS before numpy loads, unless the environment
says otherwise: the design's linear algebra is a few 2x2 to 16x16 matrices, where a
thread pool only costs (two OpenBLAS threads made a design 10x slower on a loaded
machine). Set by the program alone, never by an import; a Dask worker, where numpy may
already be loaded, limits it with threadpoolctl
(``gpcemu.campaigns.rows.limit_blas_threads``)."""

IS_PROGRAM = _os.path.basename(_sys.argv[0]) in ("gpcemu", "-m")
"""Whether this process is the ``gpcemu`` program (not an import of the library)."""


def _note(signum, frame) -> None:
    pending.append(signum)


def start() -> None:
    """As the program: the noting handlers, the BLAS request and Python's fault handler
    (a crash in native code prints the Python stack on stderr: the one trace gpcemu ever
    shows, for a fault no handler can turn into a line); otherwise nothing."""
    if IS_PROGRAM:
        _faulthandler.enable()
        _signal.signal(_signal.SIGINT, _note)
        _signal.signal(_signal.SIGTERM, _note)
        for var, value in ONE_BLAS_THREAD.items():
            _os.environ.setdefault(var, value)
