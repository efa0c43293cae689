"""Output folders that appear whole or not at all, one writer at a time.

:func:`output_folder` hands a command a fresh temporary folder beside the target; when the
command finishes, the temporary folder replaces the target (the previous one is moved
aside, then removed). If the command fails or is interrupted, the temporary folder is
removed and the previous output is left exactly as it was. While it runs, the command
holds an exclusive lock on ``.<name>.lock`` beside the target: a second command writing the
same folder is refused at once (exit 2), never interleaved. The lock file stays:
removing a lock file another command may be opening would let two writers in. The new
folder gets the user's umask.

>>> import os, tempfile
>>> d = os.path.join(tempfile.mkdtemp(), "out")
>>> with output_folder(d) as tmp:
...     _ = open(os.path.join(tmp, "a.txt"), "w").write("new")
>>> sorted(os.listdir(d))
['a.txt']
"""

from __future__ import annotations

import contextlib
import fcntl
import os
import shutil
import signal
import tempfile
from collections.abc import Iterator
from pathlib import Path

from host_tools.config import ConfigError


class OutputError(ConfigError):
    """An output folder that cannot be written now (one-line message)."""


class Terminated(BaseException):
    """SIGTERM, raised where the command is, so that its outputs unwind like on Ctrl-C."""


_signalled: list[int] = []


def on_signal(signum, frame):
    """The CLI's handler of SIGINT and SIGTERM: remember the signal, then raise where the
    program is. Python swallows an exception raised inside a finaliser or a weakref
    callback ("Exception ignored in ..."); the memory makes :func:`output_folder` refuse
    to put the output in place all the same."""
    _signalled.append(signum)
    raise KeyboardInterrupt if signum == signal.SIGINT else Terminated


def forget_signals() -> None:
    """Start a command with no signal remembered."""
    _signalled.clear()


def _raise_if_signalled() -> None:
    if _signalled:
        raise KeyboardInterrupt if _signalled[0] == signal.SIGINT else Terminated


def check_writable(target: str | os.PathLike) -> None:
    """Refuse, before any work, a target that is a file or whose folder cannot be
    written."""
    t = Path(target)
    if t.exists() and not t.is_dir():
        raise OutputError(f"--out '{target}' is a file (allowed: a directory, new or existing)")
    parent = t.resolve().parent
    while not parent.exists():
        parent = parent.parent
    if not os.access(parent, os.W_OK | os.X_OK):
        raise OutputError(
            f"--out '{target}': {parent} cannot be written (allowed: a folder you can write)"
        )


@contextlib.contextmanager
def output_folder(target: str | os.PathLike) -> Iterator[str]:
    """Yield a temporary folder to write the whole output into; see the module text."""
    check_writable(target)
    t = Path(target).resolve()
    t.parent.mkdir(parents=True, exist_ok=True)
    lock_path = t.parent / f".{t.name}.lock"
    with open(lock_path, "w") as lock:
        try:
            fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise OutputError(
                f"--out '{target}' is being written by another gpcemu command "
                f"(allowed: a folder no other command is writing)"
            ) from None
        tmp = Path(tempfile.mkdtemp(prefix=f".{t.name}.new-", dir=t.parent))
        try:
            yield str(tmp)
            _raise_if_signalled()  # a signal whose exception Python swallowed
            mask = os.umask(0)
            os.umask(mask)
            os.chmod(tmp, 0o777 & ~mask)
            old = None
            if t.exists():
                old = Path(tempfile.mkdtemp(prefix=f".{t.name}.old-", dir=t.parent))
                os.replace(t, old / "previous")
            try:
                os.replace(tmp, t)
            except BaseException:
                if old is not None:
                    os.replace(old / "previous", t)
                raise
            if old is not None:
                shutil.rmtree(old, ignore_errors=True)
        finally:
            shutil.rmtree(tmp, ignore_errors=True)
