"""gpcemu: what the engineer runs on the PC (configuration, design, quantisation, the
reference, metrics, the C and HDL handoffs, campaigns, the CLI and the API).

Importing it changes nothing in the importer's process (a notebook's BLAS threads are its
own): the thread settings are made where gpcemu owns the process, the ``gpcemu`` program
(:data:`gpcemu.cli.ONE_BLAS_THREAD`) and a campaign's workers.
"""

from pathlib import Path as _Path

import gpcemu_emulator as _emulator
import gpcemu_firmware as _firmware
from gpcemu_firmware.kernel_cache import guard as _guard

_guard(_Path(__file__).parent, [_Path(_firmware.__file__).parent, _Path(_emulator.__file__).parent])
