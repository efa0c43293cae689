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

import threading
from collections.abc import Callable
from typing import Any

from numba import njit
from numba.core import event
from numba.core.registry import CPUDispatcher

OPTIONS = {"cache": True, "nogil": True, "fastmath": False, "error_model": "python"}
"""Numba's options for every kernel (each equal to or stricter than Numba's default)."""


def kernel(*signature, **options):
    """``njit`` with :data:`OPTIONS` (a ``signature`` compiles eagerly; ``options`` may
    change ``error_model`` or turn the disk cache off for a kernel built at run time,
    never fast-math)."""
    if options.get("fastmath"):
        raise ValueError("fast-math changes the arithmetic: gpcemu's kernels never use it")
    return njit(*signature, **{**OPTIONS, **options})


class _FirstUse(CPUDispatcher):  # type: ignore[misc]
    """A kernel of one signature compiled (or loaded from the cache) when first needed,
    not at import: by a caller being compiled, or by the first call from Python. Then it
    is what an eager ``njit(signature)`` is (its compilation disabled: a call converts
    its arguments to that signature)."""

    _first_signature: tuple = ()

    def _ensure(self) -> None:
        if self._can_compile:  # type: ignore[attr-defined]
            for sig in self._first_signature:
                self.compile(sig)
            self.disable_compile()

    def get_call_template(self, args, kws):
        self._ensure()
        return super().get_call_template(args, kws)

    def _compile_for_args(self, *args, **kws):
        # called by the dispatcher's C side for a call it found no overload for; it calls
        # what this returns with the arguments (the one signature's entry point converts
        # them, as an eager kernel's does)
        if self._can_compile and len(self._first_signature) == 1:  # type: ignore[attr-defined]
            self._ensure()
            return self.overloads[self.signatures[0]].entry_point
        return super()._compile_for_args(*args, **kws)  # type: ignore[misc]


def kernel_on_first_use(*signature, **options):
    """:func:`kernel` with a ``signature``, compiled when first needed instead of at
    import (a module holding several steps loads only those a process runs)."""

    def wrap(fn):
        d: Any = kernel(**options)(fn)
        d.__class__ = _FirstUse
        d._first_signature = signature
        return d

    return wrap


def inline(*signature, **options):
    """:func:`kernel` inlined into its callers at Numba's IR level (a primitive)."""
    return kernel(*signature, inline="always", **options)


class _CompilerSection(event.Listener):
    """How deep the main thread is in Numba's compiler lock: compiling or loading a kernel
    from the cache, with llvmlite's objects half made. An interrupt raised in there (the
    CLI's signal handler raises where the program is) leaves native state that a later
    finaliser trips on (llvmlite's ``OutputString`` without its pointer; a segmentation
    fault at worst), so the handler asks to be called back instead (:func:`defer`) and
    raises when the section ends: the kernel whole, the lock released."""

    def __init__(self) -> None:
        self.depth = 0
        self.then: Callable[[], None] | None = None

    def on_start(self, event) -> None:
        if threading.current_thread() is threading.main_thread():
            self.depth += 1

    def on_end(self, event) -> None:
        if threading.current_thread() is threading.main_thread():
            self.depth -= 1
            if self.depth == 0 and self.then is not None:
                then, self.then = self.then, None
                then()


COMPILER_SECTION = _CompilerSection()
event.register("numba:compiler_lock", COMPILER_SECTION)


def defer(then: Callable[[], None]) -> bool:
    """If the main thread is inside Numba's compiler lock, call ``then`` when it leaves
    it (from the lock's release) and return True; otherwise False."""
    if COMPILER_SECTION.depth <= 0:
        return False
    COMPILER_SECTION.then = then
    return True
