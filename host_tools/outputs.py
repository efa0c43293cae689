"""Output folders that appear whole or not at all, one writer at a time, and only where
gpcemu wrote before.

:func:`output_folder` hands a command a fresh temporary folder beside the target; when the
command finishes, the temporary folder replaces the target (the previous one is moved
aside, then removed). If the command fails or is interrupted, the temporary folder is
removed and the previous output is left exactly as it was.

* **Ownership.** Every folder written here carries :data:`MANIFEST` (the command, the
  version, every file it wrote). An existing target is replaced only if it is empty or
  every file in it is one its manifest lists (or a product of the bundle's own
  ``make``, which its ``make clean`` removes); otherwise the command exits 2 naming the
  folder and the entries gpcemu did not write, and nothing is touched. There is no
  ``--force``: a folder holding a user's file is the user's to empty.
* **Paths resolved first.** ``..`` and symbolic links are resolved before anything is
  checked: a link's target is the folder judged and replaced (the link stays).
* **One writer.** While it runs, the command holds an exclusive lock on ``.<name>.lock``
  beside the target: a second command writing the same folder is refused at once (exit
  2), never interleaved. The lock file stays: removing a lock file another command may be
  opening would let two writers in. Holding the lock, the command removes the
  temporaries (``.<name>.new-*``, ``.<name>.old-*``) that a killed writer left.
* **One line on failure.** Every ``OSError`` on the way (a path under a file, a folder
  that cannot be written, a full disk) is an :class:`OutputError` naming the path:
  exit 2. The new folder gets the user's umask.

>>> import os, tempfile
>>> d = os.path.join(tempfile.mkdtemp(), "out")
>>> with output_folder(d) as tmp:
...     _ = open(os.path.join(tmp, "a.txt"), "w").write("new")
>>> sorted(os.listdir(d))                 # what it wrote, and the manifest saying so
['.gpcemu-manifest.json', 'a.txt']
"""

from __future__ import annotations

import contextlib
import fcntl
import json
import os
import shutil
import signal
import tempfile
from collections.abc import Iterable, Iterator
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
    # later signals wait (blocked) until the command has unwound: the unwinding, its
    # clean-up and its one line are never cut short by a second Ctrl-C
    signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT, signal.SIGTERM})
    raise KeyboardInterrupt if signum == signal.SIGINT else Terminated


def forget_signals() -> None:
    """Start a command with no signal remembered."""
    _signalled.clear()


def _raise_if_signalled() -> None:
    if _signalled:
        raise KeyboardInterrupt if _signalled[0] == signal.SIGINT else Terminated


MANIFEST = ".gpcemu-manifest.json"
"""The marker inside every folder gpcemu writes: ``{"gpcemu": version, "command": ...,
"files": [relative paths]}``."""
FOREIGN_SHOWN = 5
"""A refusal names at most this many of the entries gpcemu did not write."""
_command = ["gpcemu"]


def set_command(argv: list[str]) -> None:
    """The command line the manifests record (the CLI sets it)."""
    _command[:] = ["gpcemu", *argv]


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("gpcemu")
    except PackageNotFoundError:  # a source tree not installed
        return "unknown"


def _resolved(target: str | os.PathLike) -> Path:
    try:
        return Path(os.path.realpath(target))
    except (OSError, ValueError) as exc:
        raise OutputError(f"--out '{target}': {_why(exc)} (allowed: a folder path)") from None


def _os_error(target, exc: OSError, allowed: str) -> OutputError:
    return OutputError(f"--out '{target}': {_why(exc)} ({allowed})")


def _why(exc: BaseException) -> str:
    return exc.strerror if isinstance(exc, OSError) and exc.strerror else str(exc)


def _files(folder: Path) -> list[str]:
    """Every file and link under ``folder``, as sorted relative paths (an empty folder
    counts as an entry of its own)."""
    out = []
    for root, dirs, names in os.walk(folder):
        rel = Path(root).relative_to(folder)
        out += [str(rel / n) for n in names]
        out += [str(rel / d) + "/" for d in dirs if os.path.islink(os.path.join(root, d))]
        if not dirs and not names and root != str(folder):
            out.append(str(rel) + "/")
    return sorted(out)


def foreign_entries(folder: Path, scratch: Iterable[str] = ()) -> list[str]:
    """The files under an existing ``folder`` that gpcemu did not write there: all of
    them without a readable manifest; else those its manifest does not list, apart from
    the ``scratch`` names (top-level entries a bundle's own make produces)."""
    try:
        with open(folder / MANIFEST) as fh:
            listed = set(json.load(fh)["files"])
    except (OSError, ValueError, KeyError, TypeError):
        listed = set()
    scratch = tuple(scratch)
    return [
        f
        for f in _files(folder)
        if f != MANIFEST and f not in listed and f.split("/")[0] not in scratch
    ]


def check_writable(target: str | os.PathLike, scratch: Iterable[str] = ()) -> None:
    """Refuse, before any work, a target that is a file, whose folder cannot be written,
    or that holds files gpcemu did not write."""
    t = _resolved(target)
    if t.exists() and not t.is_dir():
        raise OutputError(f"--out '{target}' is a file (allowed: a directory, new or existing)")
    parent = t.parent
    while not parent.exists():
        parent = parent.parent
    if not parent.is_dir():
        raise OutputError(
            f"--out '{target}': {parent} is a file, a folder cannot be written under it "
            f"(allowed: a folder path)"
        )
    if not os.access(parent, os.W_OK | os.X_OK):
        raise OutputError(
            f"--out '{target}': {parent} cannot be written (allowed: a folder you can write)"
        )
    if t.is_dir():
        _check_owned(target, t, scratch)


def _check_owned(target, t: Path, scratch: Iterable[str]) -> None:
    try:
        foreign = foreign_entries(t, scratch)
    except OSError as exc:
        raise OutputError(
            f"--out '{target}': {_why(exc)} (allowed: a folder you can read)"
        ) from None
    if foreign:
        shown = ", ".join(foreign[:FOREIGN_SHOWN]) + (
            ", ..." if len(foreign) > FOREIGN_SHOWN else ""
        )
        raise OutputError(
            f"--out '{target}' ({t}) holds {len(foreign)} entries gpcemu did not write "
            f"({shown}; allowed: a new or empty folder, or one gpcemu wrote; "
            f"move them away or choose another --out)"
        )


def _remove_stale(t: Path) -> None:
    """Under the lock: the temporaries of this target that a killed writer left."""
    for p in t.parent.glob(f".{t.name}.new-*"):
        shutil.rmtree(p, ignore_errors=True)
    for p in t.parent.glob(f".{t.name}.old-*"):
        shutil.rmtree(p, ignore_errors=True)


def _write_manifest(tmp: Path) -> None:
    files = [f for f in _files(tmp) if f != MANIFEST]
    doc = {"gpcemu": _version(), "command": " ".join(_command), "files": files}
    with open(tmp / MANIFEST, "w") as fh:
        json.dump(doc, fh, indent=1)
        fh.write("\n")


@contextlib.contextmanager
def output_folder(target: str | os.PathLike, scratch: Iterable[str] = ()) -> Iterator[str]:
    """Yield a temporary folder to write the whole output into; see the module text.
    ``scratch``: top-level names the folder's own build may add (they are gpcemu's)."""
    scratch = tuple(scratch)
    check_writable(target, scratch)
    t = _resolved(target)
    try:
        t.parent.mkdir(parents=True, exist_ok=True)
        lock = open(t.parent / f".{t.name}.lock", "w")  # noqa: SIM115 (closed below)
    except OSError as exc:
        raise OutputError(
            f"--out '{target}': {_why(exc)} (allowed: a folder you can write)"
        ) from None
    with lock:
        try:
            fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise OutputError(
                f"--out '{target}' is being written by another gpcemu command "
                f"(allowed: a folder no other command is writing)"
            ) from None
        _remove_stale(t)
        if t.is_dir():  # again, now that no other writer can change it
            _check_owned(target, t, scratch)
        try:
            tmp = Path(tempfile.mkdtemp(prefix=f".{t.name}.new-", dir=t.parent))
        except OSError as exc:
            raise OutputError(
                f"--out '{target}': {_why(exc)} (allowed: a folder you can write)"
            ) from None
        try:
            yield str(tmp)
            _raise_if_signalled()  # a signal whose exception Python swallowed
            try:
                _commit(t, tmp)
            except OSError as exc:
                raise OutputError(
                    f"--out '{target}': {_why(exc)} (the previous output is kept)"
                ) from None
        finally:
            shutil.rmtree(tmp, ignore_errors=True)


def _commit(t: Path, tmp: Path) -> None:
    _write_manifest(tmp)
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


def check_file_writable(path: str | os.PathLike, what: str) -> None:
    """Refuse, before any work, an output file ``what`` (an option's name) that is a
    folder or whose folder does not exist or cannot be written."""
    t = _resolved(path)
    if t.is_dir():
        raise OutputError(f"{what} '{path}' is a directory (allowed: a file)")
    if not t.parent.is_dir():
        raise OutputError(f"{what} '{path}': {t.parent} is not a folder (allowed: an existing one)")
    if not os.access(t.parent, os.W_OK | os.X_OK):
        raise OutputError(
            f"{what} '{path}': {t.parent} cannot be written (allowed: a folder you can write)"
        )


@contextlib.contextmanager
def output_file(path: str | os.PathLike, what: str) -> Iterator[str]:
    """Yield a temporary path beside ``path``; on success it replaces ``path`` at once,
    on failure it is removed and ``path`` left as it was; an ``OSError`` on the way is an
    :class:`OutputError` naming ``what`` and the path."""
    check_file_writable(path, what)
    t = _resolved(path)
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{t.name}.new-", dir=t.parent)
        os.close(fd)
    except OSError as exc:
        raise OutputError(f"{what} '{path}': {_why(exc)} (allowed: a file you can write)") from None
    try:
        yield tmp
        _raise_if_signalled()
        mask = os.umask(0)
        os.umask(mask)
        os.chmod(tmp, 0o666 & ~mask)
        os.replace(tmp, t)
    except OSError as exc:
        raise OutputError(f"{what} '{path}': {_why(exc)} (the previous file is kept)") from None
    finally:
        with contextlib.suppress(FileNotFoundError):
            os.remove(tmp)
