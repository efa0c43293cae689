"""gpcemu: what the engineer runs on the PC (configuration, design, quantisation, the
reference, metrics, the C and HDL handoffs, campaigns, the CLI and the API).

Importing it changes nothing in the importer's process (a notebook's BLAS threads are its
own): the thread settings are made where gpcemu owns the process, the ``gpcemu`` program
(:mod:`gpcemu.program`) and a campaign's workers.
"""

from gpcemu import program as _program

_program.start()  # first: as the gpcemu program, its signals are noted from here on

from pathlib import Path as _Path  # noqa: E402

import gpcemu_emulator as _emulator  # noqa: E402
import gpcemu_firmware as _firmware  # noqa: E402
from gpcemu_firmware.kernel_cache import guard as _guard  # noqa: E402

_guard(_Path(__file__).parent, [_Path(_firmware.__file__).parent, _Path(_emulator.__file__).parent])
