"""The errors a user is shown, each in one line, never as a traceback: bad input
(:class:`ConfigError`, exit 2), a tool gpcemu drives that failed (:class:`ToolError`, a
compiler, a simulator: exit 1), a write the machine refused (:func:`write_refusal`,
exit 2) and a broken invariant (:class:`InvariantError`, exit 70)."""

import errno


class ConfigError(ValueError):
    """A configuration value, key or file that is not allowed (one-line message)."""


class ToolError(RuntimeError):
    """An external tool failed or is missing; the message's first line says which."""


class InvariantError(RuntimeError):
    """A run broke a property the emulator guarantees by construction (a 16-bit code
    outside its 16 bits): a bug, reported by the CLI's last-resort guard (exit 70), never
    a metric."""


WRITE_ERRNOS = frozenset(
    getattr(errno, n)
    for n in ("ENOSPC", "EFBIG", "EDQUOT", "EROFS", "EACCES", "EPERM", "ENAMETOOLONG")
)
"""What a machine says when it will not take a write: one line, exit 2, never a bug."""


def write_refusal(exc: OSError) -> str | None:
    """The one line for a write the machine refused outside the command's own outputs
    (Numba's kernel cache, a build folder), None for any other ``OSError``."""
    if exc.errno not in WRITE_ERRNOS:
        return None
    where = f" '{exc.filename}'" if exc.filename else ""
    return (
        f"gpcemu: error: a write{where} failed: {exc.strerror} "
        f"(allowed: a disk with room, paths that can be written)"
    )
