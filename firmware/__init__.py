"""The controller as it runs on the DSP28335: Q-format integer arithmetic only."""

from pathlib import Path as _Path

from gpcemu_firmware.kernel_cache import guard as _guard

_guard(_Path(__file__).parent, [])
