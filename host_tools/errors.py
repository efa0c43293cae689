"""Errors of the tools gpcemu drives (a compiler, a simulator): not bad input, but reported
the same way, in one line (``gpcemu: error: ...``, exit 1), never as a traceback."""


class ToolError(RuntimeError):
    """An external tool failed or is missing; the message's first line says which."""


class InvariantError(RuntimeError):
    """A run broke a property the emulator guarantees by construction (a 16-bit code
    outside its 16 bits): a bug, reported by the CLI's last-resort guard (exit 70), never
    a metric."""
