"""The ``gpcemu`` program with a signal sent at one chosen import (a helper the signal tests
run as ``python signal_at_import.py AT gpcemu-args...``, not a test module).

``AT`` is ``scan`` or ``MODULE:SIGNAL``. An audit hook watches the imports the command
makes once the CLI's handler is in place. ``scan`` runs the command and prints, as a JSON
list on the last line of stderr, the module of each import that a compiled module's
initialisation makes (C code calling the import system: numpy's ``import_array()``,
Numba's dispatcher loading its device arrays), where C, not Python, gets the exception a
signal raises. ``MODULE:SIGNAL`` sends SIGNAL to this process at that import of MODULE
(by name: a cold Numba cache makes the command import more, and a count would drift).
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
    found: list[str] = []
    target, sig = ("", 0) if at == "scan" else (at.split(":")[0], int(at.split(":")[1]))

    def hook(event, hook_args):
        if event != "import" or not _handler_in_place() or not _made_by_an_extension():
            return
        if at == "scan":
            found.append(hook_args[0])
        elif hook_args[0] == target and not found:
            found.append(target)
            os.kill(os.getpid(), sig)

    sys.addaudithook(hook)
    sys.argv = ["gpcemu", *args]  # the program, as its console script starts it
    from gpcemu.cli import main as gpcemu

    rc = gpcemu()
    if at == "scan":
        print(json.dumps(found), file=sys.stderr)
    elif not found:
        print(f"no import of {target} by a compiled module: no signal sent", file=sys.stderr)
    return rc


if __name__ == "__main__":
    sys.exit(main())
