"""What one configuration key allows, and the one-line refusal of a value it does not:
:class:`KeySpec` (its type, its choices, its range, a list's length, in words), the
number tests every key's type check uses, and :func:`bad`. The keys themselves are
:mod:`gpcemu.core.schema`'s (``SPECS``).

>>> KeySpec("controller.alpha", float, gt=0.0, lt=1.0).describe()
'0 < alpha < 1'
>>> str(bad("controller.p", 0, "an integer from 1 to 32"))
"config key 'controller.p' = 0 (allowed: an integer from 1 to 32)"
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass

from gpcemu.output.errors import ConfigError


def is_int(v) -> bool:
    """An integer of any kind (Python's, numpy's), not a bool."""
    return isinstance(v, numbers.Integral) and not isinstance(v, bool)


def is_real(v) -> bool:
    """A real number of any kind (Python's, numpy's), not a bool."""
    return isinstance(v, numbers.Real) and not isinstance(v, bool)


@dataclass(frozen=True)
class KeySpec:
    """What one key allows: its type, its choices (a Literal), its range (for a list, the
    range of every element) and, for a list, its length."""

    name: str
    kind: type
    choices: tuple = ()
    ge: float | None = None
    gt: float | None = None
    le: float | None = None
    lt: float | None = None
    length: tuple[int, int] = (0, 0)
    allowed: str = ""

    def describe(self) -> str:
        """What is allowed, in words."""
        if self.allowed:
            return self.allowed
        if self.choices:
            return ", ".join(self.choices)
        if self.kind is list:
            lo, hi = self.length
            return f"a list of {lo} to {hi} numbers, each {self._range('each')}"
        return self._range(self.name.split(".")[1])

    def _range(self, what: str) -> str:
        if self.kind is int:
            return f"an integer from {_num(self.ge)} to {_num(self.le)}"
        if self.ge is not None and self.le is not None and what == "each":
            return f"from {_num(self.ge)} to {_num(self.le)}"
        low = f"{_num(self.ge)} <=" if self.ge is not None else f"{_num(self.gt)} <"
        high = f"<= {_num(self.le)}" if self.le is not None else f"< {_num(self.lt)}"
        return f"{low} {what} {high}"

    def problem(self, v) -> str | None:
        """None if ``v`` is allowed, else what is allowed: its type first (a value set
        on a ``Config`` directly has not been coerced), then its range."""
        if not self._typed(v):
            return self.describe()
        if self.choices:
            return None if v in self.choices else self.describe()
        vals = v if isinstance(v, list) else [v]
        if any(isinstance(x, float) and not math.isfinite(x) for x in vals):
            return f"finite numbers: {self.describe()}"
        if isinstance(v, list):
            lo, hi = self.length
            ok = lo <= len(v) <= hi and all(self._inside(x) for x in v)
            return None if ok else self.describe()
        return None if self._inside(v) else self.describe()

    def _typed(self, v) -> bool:
        if self.kind is str:
            return isinstance(v, str)
        if self.kind is int:
            return is_int(v)
        if self.kind is float:
            return is_real(v)
        return isinstance(v, list) and all(is_real(x) for x in v)

    def _inside(self, x) -> bool:
        return not (
            (self.ge is not None and x < self.ge)
            or (self.gt is not None and x <= self.gt)
            or (self.le is not None and x > self.le)
            or (self.lt is not None and x >= self.lt)
        )

    def bounds(self) -> tuple[float, float]:
        """``(lowest, highest)`` of the range (of an element, for a list), open ends
        included as their limit."""
        lo = self.ge if self.ge is not None else self.gt
        hi = self.le if self.le is not None else self.lt
        assert lo is not None and hi is not None, self.name
        return float(lo), float(hi)


def plain(v) -> str:
    """A value as a person writes it (``0.00375``, ``2e-06``, ``'zoh'``, ``[1.0, 2.0]``), never
    ``np.float64(...)``."""
    if isinstance(v, bool) or v is None:
        return str(v)
    if isinstance(v, float):
        return repr(float(v))
    if isinstance(v, int):
        return str(int(v))
    if isinstance(v, str):
        return repr(str(v))
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(plain(x) for x in v) + "]"
    return str(v)


def _num(v) -> str:
    """A bound as a person writes it: ``0``, ``0.00375``, ``1e+06``, ``4294967295``."""
    if isinstance(v, int) and not isinstance(v, bool):
        return str(v)
    return format(float(v), "g") if v is not None else "None"


def bad(name: str, value, allowed: str, where: str = "") -> ConfigError:
    """The one-line refusal of ``name = value``."""
    return ConfigError(f"config key '{name}'{where} = {plain(value)} (allowed: {allowed})")
