"""The hardware around the firmware: plant, PWM, sensors, timing, the closed loop."""

from pathlib import Path as _Path

import gpcemu_firmware as _firmware
from gpcemu_firmware.kernel_cache import guard as _guard

_guard(_Path(__file__).parent, [_Path(_firmware.__file__).parent])
