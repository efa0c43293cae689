"""Work folders: the caller's, kept, or a temporary one of gpcemu's own, gone afterwards.

A tool that builds or runs something in a folder (the SIL library, a target's
firmware, a proof) takes ``work``: a folder the caller wants to keep and read, or
``None``, for a temporary folder that is removed when the work is done, whatever ends it.
Nothing gpcemu makes for itself is left behind in the system's temporary folder.

>>> import os
>>> with work_folder(None, "gpcemu-example-") as w:
...     (w / "x.txt").write_text("scratch")
...     made = w
7
>>> os.path.exists(made)
False
"""

from __future__ import annotations

import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path


@contextmanager
def work_folder(work: str | Path | None, prefix: str) -> Iterator[Path]:
    """``work`` (made if missing, and kept), or a new temporary folder named
    ``prefix...`` that is removed on the way out."""
    if work is not None:
        w = Path(work)
        w.mkdir(parents=True, exist_ok=True)
        yield w
        return
    with tempfile.TemporaryDirectory(prefix=prefix) as tmp:
        yield Path(tmp)
