"""Numba's on-disk cache made safe across the packages' sources.

Numba keys a cached kernel on its own source file alone. A kernel that inlines functions
or constants of another file (the loops inline the steps, the steps the layouts and the
Q-format primitives) keeps its old machine code when only that other file changes: with
a layout changed, that code indexes the arrays with the old offsets. So each package
clears its own cached kernels when any source they can depend on has changed since they
were cached: :func:`guard` hashes those sources and compares the hash with the one
stamped beside the package's caches.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

STAMP = "kernel-sources.sha256"


def _digest(roots: list[Path]) -> str:
    h = hashlib.sha256()
    for root in roots:
        for f in sorted(root.rglob("*.py")):
            if "__pycache__" not in f.parts:
                h.update(str(f.relative_to(root.parent)).encode())
                h.update(f.read_bytes())
    return h.hexdigest()


def guard(package: Path, depends_on: list[Path]) -> None:
    """Clear ``package``'s cached kernels (every ``__pycache__`` under it) if the
    sources of ``depends_on`` (the package itself included) have changed since the
    stamp was written; a package that cannot be written to is left as it is."""
    digest = _digest([package, *depends_on])
    stamp = package / "__pycache__" / STAMP
    try:
        if stamp.is_file() and stamp.read_text() == digest:
            return
        for cache in package.rglob("__pycache__"):
            for f in (*cache.glob("*.nbi"), *cache.glob("*.nbc")):
                f.unlink(missing_ok=True)
        stamp.parent.mkdir(exist_ok=True)
        stamp.write_text(digest)
    except OSError:
        return
