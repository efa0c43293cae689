"""Which kernels a gpcemu command compiles, and how long each takes.

    python scripts/compile_times.py [--cold] [--min S] -- COMMAND ARGS...

Runs ``gpcemu COMMAND ARGS...`` in this process with a timer around Numba's
``Dispatcher.compile`` and prints, nested as they happen, every compilation that took at
least ``--min`` seconds (default 0.5), then the count and the total. ``--cold``: with a
fresh ``NUMBA_CACHE_DIR`` (a temporary folder), so that everything the command needs is
compiled, as on a new user's first run; otherwise with the cache as it is (a warm one
compiles nothing). The command's own output goes to /dev/null.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import sys
import tempfile
import time


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cold", action="store_true", help="a fresh NUMBA_CACHE_DIR")
    ap.add_argument("--min", type=float, default=0.5, help="seconds worth a line")
    ap.add_argument("command", nargs=argparse.REMAINDER)
    a = ap.parse_args()
    cmd = a.command[1:] if a.command[:1] == ["--"] else a.command
    if not cmd:
        ap.error("give a gpcemu command after --")
    tmp = tempfile.TemporaryDirectory(prefix="gpcemu-cold-") if a.cold else None
    if tmp is not None:
        os.environ["NUMBA_CACHE_DIR"] = tmp.name
    from numba.core import dispatcher  # after NUMBA_CACHE_DIR: Numba reads it at import

    original = dispatcher.Dispatcher.compile
    depth, lines, total = [0], [], [0, 0.0]

    def timed(self, sig):
        depth[0] += 1
        t0 = time.perf_counter()
        try:
            return original(self, sig)
        finally:
            depth[0] -= 1
            dt = time.perf_counter() - t0
            name = f"{self.py_func.__module__}.{self.py_func.__qualname__}"
            if depth[0] == 0:
                total[0] += 1
                total[1] += dt
            if dt >= a.min:
                lines.append(f"{'  ' * depth[0]}{dt:7.2f} s  {name}")

    dispatcher.Dispatcher.compile = timed
    from gpcemu.cli import main as gpcemu

    sys.argv = ["gpcemu", *cmd]
    with open(os.devnull, "w") as null, contextlib.redirect_stdout(null):
        rc = gpcemu()
    print("\n".join(lines))
    what = f"{total[0]} kernels compiled or loaded from the cache"
    print(f"gpcemu {' '.join(cmd)}: {what}, {total[1]:.2f} s in all")
    if tmp is not None:
        tmp.cleanup()
    return rc or 0


if __name__ == "__main__":
    sys.exit(main())
