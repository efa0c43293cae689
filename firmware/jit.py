"""The one Numba policy: every compiled function of gpcemu takes its options from here.

``OPTIONS``: cached on disk (made safe across source files by
:mod:`gpcemu_firmware.kernel_cache`), free of the GIL, no fast-math (no reassociation, no
contraction: the steps are bit-exact with their C and their plain golden models), and
Python's error model (a division by zero raises; :func:`kernel` may ask for numpy's where
a kernel's own arithmetic is known safe: one in emulator/hw_segments.py).

>>> OPTIONS["fastmath"], OPTIONS["cache"]
(False, True)
>>> @kernel(cache=False)  # a doctest has no file to cache beside
... def twice(x):
...     return 2 * x
>>> twice(21)
42
"""

from __future__ import annotations

from numba import njit

OPTIONS = {"cache": True, "nogil": True, "fastmath": False, "error_model": "python"}
"""Numba's options for every kernel (each equal to or stricter than Numba's default)."""


def kernel(*signature, **options):
    """``njit`` with :data:`OPTIONS` (a ``signature`` compiles eagerly; ``options`` may
    change ``error_model`` or turn the disk cache off for a kernel built at run time,
    never fast-math)."""
    if options.get("fastmath"):
        raise ValueError("fast-math changes the arithmetic: gpcemu's kernels never use it")
    return njit(*signature, **{**OPTIONS, **options})


def inline(*signature, **options):
    """:func:`kernel` inlined into its callers at Numba's IR level (a primitive)."""
    return kernel(*signature, inline="always", **options)
