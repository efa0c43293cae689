"""Numba's on-disk cache made safe across the packages' sources.

Numba keys a cached kernel on its own source file alone. A kernel that inlines functions
or constants of another file (the loops inline the steps, the steps the layouts and the
Q-format primitives) keeps its old machine code when only that other file changes: with
a layout changed, that code indexes the arrays with the old offsets. So each package
clears its own cached kernels when any source they can depend on has changed since they
were cached: :func:`guard` hashes those sources and compares the hash with the one
stamped beside each place Numba may keep the package's kernels:

* in the tree, every ``__pycache__`` under the package (Numba's default);
* under ``NUMBA_CACHE_DIR`` when it is set (a cluster's shared cache), and under the
  user-wide cache (``$XDG_CACHE_HOME/numba``, where Numba goes when the tree cannot be
  written, as in an installed wheel): for each source folder ``D`` of the package,
  ``ROOT/<name of D>_<SHA-1 of D's absolute path>``, as Numba names it. Such a place is
  stamped before Numba first writes there (a place without a stamp but with kernels
  would be cleared: every kernel compiled twice).
"""

from __future__ import annotations

import hashlib
import os
import shutil
from pathlib import Path

STAMP = "kernel-sources.sha256"


def _digest(roots: list[Path]) -> str:
    """The sources of ``roots``, in order, by their paths inside each root: the same
    whatever name or link a root was reached by (the import names' links of
    ``.import-names/`` and the folders they point at give one digest)."""
    h = hashlib.sha256()
    for i, root in enumerate(roots):
        h.update(f"root {i}\n".encode())
        for f in sorted(root.rglob("*.py")):
            if "__pycache__" not in f.parts:
                h.update(f.relative_to(root).as_posix().encode())
                h.update(f.read_bytes())
    return h.hexdigest()


def external_roots() -> list[Path]:
    """The cache folders outside the tree Numba may use here: ``NUMBA_CACHE_DIR`` if set,
    and the user-wide one."""
    roots = []
    if os.environ.get("NUMBA_CACHE_DIR"):
        roots.append(Path(os.environ["NUMBA_CACHE_DIR"]))
    xdg = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    roots.append(Path(xdg) / "numba")
    return roots


def numba_subpath(folder: Path) -> str:
    """The folder name Numba gives, under a cache root, to the kernels of the sources in
    ``folder`` (``numba.core.caching._CacheLocator.get_suitable_cache_subpath``)."""
    path = os.path.abspath(folder)
    return f"{os.path.basename(path)}_{hashlib.sha1(path.encode()).hexdigest()}"


def _source_dirs(package: Path) -> list[Path]:
    return sorted(
        {f.parent for f in package.rglob("*.py") if "__pycache__" not in f.parts} | {package}
    )


def _renew(stamp: Path, digest: str, clear) -> None:
    try:
        if stamp.is_file() and stamp.read_text() == digest:
            return
        clear()
        stamp.parent.mkdir(parents=True, exist_ok=True)
        stamp.write_text(digest)
    except OSError:  # a place that cannot be written holds no kernel of ours either
        return


def guard(package: Path, depends_on: list[Path]) -> None:
    """Clear ``package``'s cached kernels, in every place Numba may keep them (see the
    module text), if the sources of ``depends_on`` (the package itself included) have
    changed since that place's stamp was written; a place that cannot be written to is
    left as it is."""
    digest = _digest([package, *depends_on])

    def clear_tree():
        for cache in package.rglob("__pycache__"):
            for f in (*cache.glob("*.nbi"), *cache.glob("*.nbc")):
                f.unlink(missing_ok=True)

    _renew(package / "__pycache__" / STAMP, digest, clear_tree)
    explicit = os.environ.get("NUMBA_CACHE_DIR")
    for root in external_roots():
        # a root Numba will write to is stamped before it does (else the next process,
        # finding kernels and no stamp, would take them for stale ones): the one the
        # user set, and the user-wide one once it exists or when the tree cannot take
        # the package's kernels
        will_use = (explicit and root == Path(explicit)) or not os.access(package, os.W_OK)
        if not root.is_dir() and not will_use:
            continue
        dirs = [root / numba_subpath(d) for d in _source_dirs(package)]

        def clear_external(dirs=dirs):
            for d in dirs:
                shutil.rmtree(d, ignore_errors=True)

        _renew(dirs[0] / STAMP, digest, clear_external)
