"""gpcemu's version, stated once: ``pyproject.toml``'s, as the installed package reports it
(``unknown`` in a source tree that was never installed)."""

from __future__ import annotations


def version() -> str:
    """The installed gpcemu's version."""
    from importlib.metadata import PackageNotFoundError
    from importlib.metadata import version as _installed

    try:
        return _installed("gpcemu")
    except PackageNotFoundError:
        return "unknown"
