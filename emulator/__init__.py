"""The hardware around the firmware: plant, PWM, sensors, timing, the closed loop."""

from pathlib import Path as _Path

from firmware.kernel_cache import guard as _guard

_HERE = _Path(__file__).parent
_guard(_HERE, [_HERE.parent / "firmware"])
