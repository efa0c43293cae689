"""What the engineer runs on the PC: design, quantisation, reference, metrics, CLI.

Importing it changes nothing in the importer's process (a notebook's BLAS threads are its
own): the thread settings are made where gpcemu owns the process, the ``gpcemu`` program
(:data:`host_tools.cli.ONE_BLAS_THREAD`) and a campaign's workers.
"""

from pathlib import Path as _Path

from firmware.kernel_cache import guard as _guard

_HERE = _Path(__file__).parent
_guard(_HERE, [_HERE.parent / "firmware", _HERE.parent / "emulator"])
