"""Output folders that appear whole or not at all, one writer at a time, and only where
gpcemu wrote before.

:func:`output_folder` hands a command a fresh temporary folder beside the target; when the
command finishes, the temporary folder replaces the target (the previous one is moved
aside, then removed). If the command fails or is interrupted, the temporary folder is
removed and the previous output is left exactly as it was.

* **Ownership, judged by content.** Every folder written here carries its manifest
  (:mod:`gpcemu.output.manifest`: the command, the version, every file it wrote with its
  size and SHA-256). An existing
  target is replaced only if it is empty or every file in it is one its manifest lists,
  unchanged since (or a product of the bundle's own ``make``, which its ``make clean``
  removes); otherwise the command exits 2 naming the folder and the entries gpcemu did
  not write (or that changed), and nothing is touched. It is judged before the work (by
  names, kinds and sizes: a folder of traces is read once) and again at the swap, by
  content too: the old folder is moved aside first and judged where it lies, so a file a
  user adds or edits while the command runs puts the old folder back, whole. There is no
  ``--force``: a folder holding a user's file is the user's to empty.
* **Paths resolved first.** ``..`` and symbolic links are resolved before anything is
  checked: a link's target is the folder judged and replaced (the link stays).
* **One writer.** While it runs, the command holds an exclusive lock on ``.<name>.lock``
  beside the target: a second command writing the same folder is refused at once (exit
  2), never interleaved. The lock file stays: removing a lock file another command may be
  opening would let two writers in. It is opened without following a link and without
  truncating: a link, a FIFO or a folder there is refused. Holding the lock, the
  command removes the temporaries that a killed writer left, matched exactly
  (``.<name>.new-`` or ``.<name>.old-`` and eight hex digits; no user text is a pattern).
* **Names that fit.** A target's name leaves room for its hidden companions (lock,
  temporaries, a campaign's journal) within the file system's name length.
* **One line on failure.** Every ``OSError`` on the way (a path under a file, a folder
  that cannot be written, a full disk, a name too long), the command's own writes into
  the temporary folder included, is an :class:`OutputError` naming the path: exit 2.
  The new folder gets the user's umask.

>>> import os, tempfile
>>> d = os.path.join(tempfile.mkdtemp(), "out")
>>> with output_folder(d) as tmp:
...     _ = open(os.path.join(tmp, "a.txt"), "w").write("new")
>>> sorted(os.listdir(d))                 # what it wrote, and the manifest saying so
['.gpcemu-manifest.json', 'a.txt']
"""

from __future__ import annotations

import contextlib
import errno
import fcntl
import os
import re
import secrets
import shutil
import stat
import tempfile
from collections.abc import Iterable, Iterator
from pathlib import Path

from gpcemu.output.errors import ConfigError
from gpcemu.output.manifest import foreign_entries, write_manifest
from gpcemu.output.signals import check_signals


class OutputError(ConfigError):
    """An output folder that cannot be written now (one-line message)."""


COMPANION_MAX = len("..journal.jsonl")
"""The longest hidden companion of a target named N: ``.N.journal.jsonl`` (a campaign's
journal; the lock ``.N.lock``, the temporaries ``.N.new-XXXXXXXX`` are shorter)."""
_TEMP = re.compile(r"\.(?P<name>.+)\.(?:new|old)-[0-9a-f]{8}\Z", re.DOTALL)
FOREIGN_SHOWN = 5
"""A refusal names at most this many of the entries gpcemu did not write."""


def _resolved(target: str | os.PathLike) -> Path:
    try:
        return Path(os.path.realpath(target))
    except (OSError, ValueError) as exc:
        raise OutputError(f"--out '{target}': {_why(exc)} (allowed: a folder path)") from None


def _os_error(target, exc: OSError, allowed: str) -> OutputError:
    return OutputError(f"--out '{target}': {_why(exc)} ({allowed})")


def _why(exc: BaseException) -> str:
    return exc.strerror if isinstance(exc, OSError) and exc.strerror else str(exc)


def _probe(folder: Path, what: str, path) -> None:
    """Make and remove a folder in ``folder``: the one test of "can be written" that a
    read-only mount, ``/proc`` or a full inode table cannot pass by permission bits."""
    try:
        os.rmdir(tempfile.mkdtemp(prefix=".gpcemu-probe-", dir=folder))
    except OSError as exc:
        raise OutputError(
            f"{what} '{path}': {folder} cannot be written ({_why(exc)}; allowed: a folder "
            f"you can write)"
        ) from None


def _name_max(folder: Path) -> int:
    try:
        return os.pathconf(folder, "PC_NAME_MAX")
    except (OSError, ValueError):
        return 255


def check_writable(target: str | os.PathLike, scratch: Iterable[str] = ()) -> None:
    """Refuse, before any work, a target that is a file, whose folder cannot be written,
    whose name leaves no room for its companions, or that holds files gpcemu did not
    write."""
    if not str(target):
        raise OutputError("--out '' is empty (allowed: a folder path)")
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
    _probe(parent, "--out", target)
    longest = _name_max(parent) - COMPANION_MAX
    if len(os.fsencode(t.name)) > longest:
        raise OutputError(
            f"--out '{target}': the name is {len(os.fsencode(t.name))} bytes long "
            f"(allowed: at most {longest}, room for its hidden companions)"
        )
    if t.is_dir():
        _check_owned(target, t, scratch, deep=False)


def _check_owned(
    target, t: Path, scratch: Iterable[str], shown_as: Path | None = None, deep: bool = True
) -> None:
    """Refuse a folder that holds entries gpcemu did not write. Before the work the check
    is by names, kinds and sizes (a folder of gigabytes of traces is read once, not three
    times); at the swap, where it decides, by content too."""
    try:
        foreign = foreign_entries(t, scratch, deep)
    except OSError as exc:
        raise OutputError(
            f"--out '{target}': {_why(exc)} (allowed: a folder you can read)"
        ) from None
    if foreign:
        shown = ", ".join(foreign[:FOREIGN_SHOWN]) + (
            ", ..." if len(foreign) > FOREIGN_SHOWN else ""
        )
        raise OutputError(
            f"--out '{target}' ({shown_as or t}) holds {len(foreign)} entries gpcemu did not "
            f"write ({shown}; allowed: a new or empty folder, or one gpcemu wrote and nobody "
            f"changed since; move them away or choose another --out)"
        )


def open_companion(path: str | os.PathLike, what: str, flags: int, mode: str):
    """Open a command's own hidden file (a lock, a journal) at ``path`` as a file object
    of ``mode``: never through a symbolic link, never blocking (a FIFO), never a folder
    or a device; ``flags`` are the ``os.open`` flags beyond those. One line naming
    ``what`` and the path otherwise."""
    base = os.O_NOFOLLOW | os.O_NONBLOCK | os.O_CLOEXEC
    try:
        fd = os.open(path, flags | base, 0o666)
    except OSError as exc:
        if exc.errno in (errno.ELOOP, errno.EMLINK) or os.path.islink(path):
            why = "is a symbolic link"
        elif exc.errno == errno.EISDIR:
            why = "is a folder"
        else:
            why = _why(exc)
        raise OutputError(
            f"{what} '{path}': {why} (allowed: a regular file gpcemu writes, or nothing there)"
        ) from None
    st = os.fstat(fd)
    if not stat.S_ISREG(st.st_mode):
        os.close(fd)
        raise OutputError(
            f"{what} '{path}': is not a regular file (a FIFO, a device or a socket; "
            f"allowed: a regular file gpcemu writes, or nothing there)"
        )
    os.set_blocking(fd, True)
    return os.fdopen(fd, mode)


def _remove_stale(t: Path) -> None:
    """Under the lock: the temporaries of this target that a killed writer left, matched
    by name exactly."""
    for name in os.listdir(t.parent):
        m = _TEMP.match(name)
        if m and m["name"] == t.name:
            p = t.parent / name
            if p.is_dir() and not p.is_symlink():
                shutil.rmtree(p, ignore_errors=True)
            else:
                with contextlib.suppress(OSError):
                    os.remove(p)


def _temp_dir(t: Path, kind: str) -> Path:
    """A fresh temporary folder ``.<name>.<kind>-XXXXXXXX`` beside the target."""
    while True:
        p = t.parent / f".{t.name}.{kind}-{secrets.token_hex(4)}"
        try:
            os.mkdir(p, 0o700)
            return p
        except FileExistsError:
            continue


@contextlib.contextmanager
def output_folder(target: str | os.PathLike, scratch: Iterable[str] = ()) -> Iterator[str]:
    """Yield a temporary folder to write the whole output into; see the module text.
    ``scratch``: top-level names the folder's own build may add (they are gpcemu's)."""
    scratch = tuple(scratch)
    check_writable(target, scratch)
    t = _resolved(target)
    try:
        t.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise _os_error(target, exc, "allowed: a folder you can write") from None
    lock = open_companion(
        t.parent / f".{t.name}.lock", "--out's lock", os.O_RDWR | os.O_CREAT, "r+"
    )
    with lock:
        try:
            fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise OutputError(
                f"--out '{target}' is being written by another gpcemu command "
                f"(allowed: a folder no other command is writing)"
            ) from None
        try:
            _remove_stale(t)
            tmp = _temp_dir(t, "new")
        except OSError as exc:
            raise _os_error(target, exc, "allowed: a folder you can write") from None
        try:
            try:
                yield str(tmp)
            except OSError as exc:  # the command's own writes: a full disk, a long name
                where = f" ({exc.filename})" if exc.filename else ""
                raise OutputError(
                    f"--out '{target}': {_why(exc)}{where} while writing "
                    f"(the previous output is kept)"
                ) from None
            check_signals()  # a signal whose exception Python swallowed
            try:
                _commit(target, t, tmp, scratch)
            except OSError as exc:
                raise OutputError(
                    f"--out '{target}': {_why(exc)} (the previous output is kept)"
                ) from None
        finally:
            shutil.rmtree(tmp, ignore_errors=True)


def _commit(target, t: Path, tmp: Path, scratch: tuple[str, ...]) -> None:
    """Swap ``tmp`` in as ``t``: the old folder is moved aside first and judged where it
    lies (nothing can be added to it by its path any more); a foreign entry in it puts
    it back as it was and refuses."""
    write_manifest(tmp)
    mask = os.umask(0)
    os.umask(mask)
    os.chmod(tmp, 0o777 & ~mask)
    old = None
    if t.exists():
        old = _temp_dir(t, "old")
        os.replace(t, old / "previous")
        try:
            _check_owned(target, old / "previous", scratch, shown_as=t)
        except OutputError:
            os.replace(old / "previous", t)
            os.rmdir(old)
            raise
    try:
        os.replace(tmp, t)
    except BaseException:
        if old is not None:
            os.replace(old / "previous", t)
        raise
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)


def check_file_writable(path: str | os.PathLike, what: str) -> None:
    """Refuse, before any work, an output file ``what`` (an option's name) that is empty,
    a folder, not a regular file (a FIFO, a device), or whose folder does not exist or
    cannot be written."""
    if not str(path):
        raise OutputError(f"{what} '' is empty (allowed: a file path)")
    t = _resolved(path)
    if t.is_dir():
        raise OutputError(f"{what} '{path}' is a directory (allowed: a file)")
    if t.exists() and not t.is_file():
        raise OutputError(
            f"{what} '{path}' is not a regular file (a FIFO, a device or a socket; allowed: a file)"
        )
    if not t.parent.is_dir():
        raise OutputError(f"{what} '{path}': {t.parent} is not a folder (allowed: an existing one)")
    if not os.access(t.parent, os.W_OK | os.X_OK):
        raise OutputError(
            f"{what} '{path}': {t.parent} cannot be written (allowed: a folder you can write)"
        )
    _probe(t.parent, what, path)
    longest = _name_max(t.parent) - len(".new-XXXXXXXX") - 1
    if len(os.fsencode(t.name)) > longest:
        raise OutputError(
            f"{what} '{path}': the name is {len(os.fsencode(t.name))} bytes long "
            f"(allowed: at most {longest}, room for its temporary)"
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
        check_signals()
        mask = os.umask(0)
        os.umask(mask)
        os.chmod(tmp, 0o666 & ~mask)
        os.replace(tmp, t)
    except OSError as exc:
        raise OutputError(f"{what} '{path}': {_why(exc)} (the previous file is kept)") from None
    finally:
        with contextlib.suppress(FileNotFoundError):
            os.remove(tmp)
