"""The ``gpcemu`` command line: one module per command, each option declared once.

Every bad input ends in one line on stderr, ``gpcemu: error: ...``, and exit code 2,
before any output file is written; an exception that still escapes a command is one
line, ``gpcemu: internal error: ...``, and exit code 70, never a traceback. Each
command's module declares its options (:mod:`host_tools.cli.options`: type, range,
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

from host_tools.cli import options
from host_tools.config import ConfigError
from host_tools.errors import ToolError
from host_tools.outputs import Terminated, forget_signals, on_signal

COMMANDS = ("simulate", "sweep", "tune", "quantize", "bench", "codegen", "hdl", "paper", "sil")
"""The commands, each a module ``host_tools.cli.NAME`` with ``HELP``, ``OPTIONS``, ``run``."""
INTERNAL_ERROR = 70
"""Exit code of an exception that escaped a command (EX_SOFTWARE of sysexits.h)."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # one line, exit 2 (argparse prints usage too)
        raise ConfigError(re.sub(r"^argument [^:]+: (?=--)", "", message))


def command(name: str):
    """The module of command ``name``."""
    return importlib.import_module(f"host_tools.cli.{name}")


def parser() -> argparse.ArgumentParser:
    """The whole command line, from each command's declared options."""
    p = _Parser(
        prog="gpcemu",
        description="Emulator of a GPC rate-loop servo firmware "
        "(DSP28335 + FPGA PWM + DC torque motor).",
    )
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)
    for name in COMMANDS:
        mod = command(name)
        options.add(sub.add_parser(name, help=mod.HELP, description=mod.HELP), *mod.OPTIONS)
    return p


def _run(args) -> int:
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)  # a numpy warning is a bug: exit 70
        return command(args.command).run(args)


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``gpcemu`` console script. Ctrl-C and SIGTERM end the command
    with one line and exit 130 or 143; outputs written so far are discarded, the previous
    ones kept (:mod:`host_tools.outputs`)."""
    in_main = threading.current_thread() is threading.main_thread()
    forget_signals()
    previous = (
        (signal.signal(signal.SIGTERM, on_signal), signal.signal(signal.SIGINT, on_signal))
        if in_main
        else None
    )
    try:
        return _run(parser().parse_args(argv))
    except ConfigError as exc:
        print(f"gpcemu: error: {exc}", file=sys.stderr)
        return 2
    except ToolError as exc:
        print(f"gpcemu: error: {str(exc).splitlines()[0]}", file=sys.stderr)
        return 1
    except BrokenPipeError:  # `gpcemu ... | head`: the reader left, not an error
        sys.stderr.close()
        return 0
    except KeyboardInterrupt:
        print("gpcemu: interrupted", file=sys.stderr)
        return 130
    except Terminated:
        print("gpcemu: interrupted (terminated)", file=sys.stderr)
        return 143
    except Exception as exc:  # the last resort: a bug, never a traceback
        text = str(exc).splitlines()[0] if str(exc) else ""
        print(
            f"gpcemu: internal error: {type(exc).__name__}: {text}; "
            f"please report it with the command",
            file=sys.stderr,
        )
        return INTERNAL_ERROR
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous[0])
            signal.signal(signal.SIGINT, previous[1])
