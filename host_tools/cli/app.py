"""The ``gpcemu`` application behind :func:`gpcemu.cli.main`: one module per
command, each option declared once.

Every bad input ends in one line on stderr, ``gpcemu: error: ...``, and exit code 2,
before any output file is written; an exception that still escapes a command is one
line, ``gpcemu: internal error: ...``, and exit code 70, never a traceback. Each
command's module declares its options (:mod:`gpcemu.cli.options`: type, range,
default and help from one table) and its ``run``; the heavy modules a command uses are
imported when it runs, so that ``gpcemu simulate`` does not pay for matplotlib, the C
compiler or the paper's experiments it does not use.
"""

from __future__ import annotations

import argparse
import importlib
import re
import signal
import sys
import threading
import warnings

import gpcemu.cli.options as options
from gpcemu.output.errors import ConfigError, ToolError, write_refusal
from gpcemu.output.manifest import set_command
from gpcemu.output.signals import Terminated, forget_signals, on_signal, signalled
from gpcemu.version import version

COMMANDS = ("simulate", "sweep", "tune", "quantize", "bench", "codegen", "hdl", "paper", "sil")
"""The commands, each a module ``gpcemu.cli.NAME`` with ``HELP``, ``OPTIONS``, ``run``."""
INTERNAL_ERROR = 70
"""Exit code of an exception that escaped a command (EX_SOFTWARE of sysexits.h)."""


_INTERRUPTED = {
    True: (130, "gpcemu: interrupted"),
    False: (143, "gpcemu: interrupted (terminated)"),
}
"""Exit code and line of a command a signal ended, by whether it was SIGINT (Ctrl-C)."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # one line, exit 2 (argparse prints usage too)
        raise ConfigError(re.sub(r"^argument [^:]+: (?=--)", "", message))


class _Version(argparse.Action):
    """``--version``: the installed package's version, read when it is asked for (reading
    the package's metadata costs about 40 ms, which every other command line saves)."""

    def __init__(self, option_strings, dest=argparse.SUPPRESS, **kwargs):
        kwargs.setdefault("help", "show program's version number and exit")
        super().__init__(option_strings, dest=dest, default=argparse.SUPPRESS, nargs=0, **kwargs)

    def __call__(self, parser, namespace, values, option_string=None):
        print(f"gpcemu {version()}")
        parser.exit()


def command(name: str):
    """The module of command ``name``."""
    return importlib.import_module(f"gpcemu.cli.{name}")


def parser() -> argparse.ArgumentParser:
    """The whole command line, from each command's declared options."""
    p = _Parser(
        prog="gpcemu",
        description="Emulator of a GPC rate-loop servo firmware "
        "(DSP28335 + FPGA PWM + DC torque motor).",
    )
    p.add_argument("--version", action=_Version)
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)
    for name in COMMANDS:
        mod = command(name)
        options.add(sub.add_parser(name, help=mod.HELP, description=mod.HELP), *mod.OPTIONS)
    return p


def _run(args) -> int:
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)  # a numpy warning is a bug: exit 70
        return command(args.command).run(args)


def main(argv: list[str] | None = None, pending: list[int] | None = None) -> int:
    """Run the command line ``argv``. Ctrl-C and SIGTERM end the command with one line and
    exit 130 or 143; outputs written so far are discarded, the previous ones kept
    (:mod:`gpcemu.output.folders`). ``pending``: signals that arrived before this was called
    (during the imports); they end the command at once, the same way."""
    in_main = threading.current_thread() is threading.main_thread()
    forget_signals()
    set_command(sys.argv[1:] if argv is None else list(argv))
    mask = signal.pthread_sigmask(signal.SIG_BLOCK, []) if in_main else None
    previous = (
        (signal.signal(signal.SIGTERM, on_signal), signal.signal(signal.SIGINT, on_signal))
        if in_main
        else None
    )
    hooks = (sys.unraisablehook, sys.excepthook)
    sys.unraisablehook, sys.excepthook = _unraisable, _excepthook
    msg = None
    try:
        if pending:
            on_signal(pending[0], None)
        rc = _run(parser().parse_args(argv))
    except ConfigError as exc:
        rc, msg = 2, f"gpcemu: error: {exc}"
    except ToolError as exc:
        rc, msg = 1, f"gpcemu: error: {str(exc).splitlines()[0]}"
    except BrokenPipeError:  # `gpcemu ... | head`: the reader left, not an error
        sys.stderr.close()
        rc = 0
    except OSError as exc:  # a write the machine refused outside the outputs: one line
        refused = write_refusal(exc)
        rc, msg = (2, refused) if refused else (INTERNAL_ERROR, _internal(exc))
    except KeyboardInterrupt:
        rc, msg = _INTERRUPTED[True]
    except Terminated:
        rc, msg = _INTERRUPTED[False]
    except Exception as exc:  # the last resort: a bug, never a traceback
        rc, msg = INTERNAL_ERROR, _internal(exc)
    finally:
        sys.unraisablehook, sys.excepthook = hooks
        if previous is not None:
            signal.signal(signal.SIGTERM, previous[0])
            signal.signal(signal.SIGINT, previous[1])
        if mask is not None:  # a signal held back while the command unwound: now theirs
            signal.pthread_sigmask(signal.SIG_SETMASK, mask)
    if rc not in (130, 143) and signalled() is not None:
        # the signal's exception was raised inside a library that turned it into one of
        # its own (matplotlib's C code reports "Invalid bounding box" for a conversion
        # the interrupt cut short), or inside a finaliser, where Python swallows it: the
        # command was interrupted, whatever it then raised or returned
        rc, msg = _INTERRUPTED[signalled() == signal.SIGINT]
    forget_signals()  # the signal was this command's: not the next call's in this process
    if msg is not None:
        print(msg, file=sys.stderr)
    return rc


def _internal(exc: BaseException) -> str:
    text = str(exc).splitlines()[0] if str(exc) else ""
    return (
        f"gpcemu: internal error: {type(exc).__name__}: {text}; please report it with the command"
    )


def _unraisable(u) -> None:
    """What a finaliser or a weakref callback raised, which Python cannot raise further:
    once the command noted a signal, nothing (the interrupt itself, raised there, or what
    the interrupt broke: llvmlite's ``OutputString``, cut short in its ``__init__``, fails
    in its ``__del__``); the command ends with its one line, 130 or 143. Otherwise as
    Python prints it."""
    if signalled() is None:
        sys.__unraisablehook__(u)


def _excepthook(exc_type, exc, tb) -> None:
    """An exception that C code printed itself (``PyErr_Print``) and went on: Numba's
    dispatcher, loading its device-array module, prints the exception that import raised,
    so a signal arriving just then printed a traceback before gpcemu's line. As
    :func:`_unraisable`: nothing once the command noted a signal, otherwise as Python
    prints it."""
    if signalled() is None:
        sys.__excepthook__(exc_type, exc, tb)
