"""The ``gpcemu`` program with a signal sent at one chosen import (a helper the signal tests
run as ``python signal_at_import.py AT gpcemu-args...``, not a test module).

``AT`` is ``scan`` or ``N:SIGNAL``. An audit hook counts the imports the command makes
once the CLI's handler is in place. ``scan`` runs the command and prints, as a JSON list
on the last line of stderr, the count of each import that a compiled module's
initialisation makes (C code calling the import system: numpy's ``import_array()``,
Numba's dispatcher loading its device arrays), where C, not Python, gets the exception a
signal raises. ``N:SIGNAL`` sends SIGNAL to this process at import N.
"""

from __future__ import annotations

import json
import os
import signal
import sys

_EXTENSION_INIT = ("create_dynamic", "exec_dynamic")


def _handler_in_place() -> bool:
    return getattr(signal.getsignal(signal.SIGTERM), "__name__", "") == "on_signal"


def _made_by_an_extension() -> bool:
    """Whether the import under way was started by a compiled module's initialisation."""
    f = sys._getframe(2)
    while f is not None and f.f_code.co_name != "_find_and_load":
        f = f.f_back
    caller = f.f_back if f is not None else None
    if caller is None or caller.f_code.co_name != "_call_with_frames_removed":
        return False
    return getattr(caller.f_locals.get("f"), "__name__", "") in _EXTENSION_INIT


def main() -> int:
    at, args = sys.argv[1], sys.argv[2:]
    count, found = [0], []
    kill_at, sig = (0, 0) if at == "scan" else map(int, at.split(":"))

    def hook(event, _args):
        if event != "import" or not _handler_in_place():
            return
        count[0] += 1
        if at == "scan" and _made_by_an_extension():
            found.append(count[0])
        elif count[0] == kill_at:
            os.kill(os.getpid(), sig)

    sys.addaudithook(hook)
    sys.argv = ["gpcemu", *args]  # the program, as its console script starts it
    from gpcemu.cli import main as gpcemu

    rc = gpcemu()
    if at == "scan":
        print(json.dumps(found), file=sys.stderr)
    elif count[0] < kill_at:
        print(f"only {count[0]} imports: no signal sent", file=sys.stderr)
    return rc


if __name__ == "__main__":
    sys.exit(main())
