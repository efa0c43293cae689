"""The generated C as one bundle's arithmetic compiles it: a bundle's ``gpc_ctrl.c`` is
one text for every arithmetic, so a rule about what the Q-format step contains (no
``float``) or the single-precision step (no ``double``) is checked on the text the C
preprocessor leaves for that bundle, its own headers included and expanded (the system
headers stubbed out, so that only the bundle's code remains)."""

from __future__ import annotations

import subprocess
import tempfile
from pathlib import Path

SYSTEM = ("stdint.h", "stdbool.h", "stddef.h", "float.h", "string.h")
"""The system headers the step includes, stubbed (their contents are not the step's)."""


def preprocessed(files: dict[str, str], name: str = "gpc_ctrl.c") -> str:
    """``files[name]`` after the C preprocessor, with the bundle's other ``files`` as its
    headers and the system headers empty: the code its arithmetic compiles."""
    with tempfile.TemporaryDirectory(prefix="gpcemu-cpp-") as tmp:
        d = Path(tmp)
        stub = d / "stub"
        stub.mkdir()
        for h in SYSTEM:
            (stub / h).write_text("")
        for fname, text in files.items():
            (d / fname).write_text(text)
        r = subprocess.run(
            ["gcc", "-E", "-P", "-nostdinc", f"-I{stub}", str(d / name)],
            capture_output=True,
            text=True,
            check=True,
        )
    return r.stdout
