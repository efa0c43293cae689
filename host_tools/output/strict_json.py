"""Strict JSON out: never ``NaN`` or ``Infinity`` (which are not JSON).

A value that is not finite becomes ``null``, and the object gains a ``"non_finite"``
entry saying which value it was and what it held, so that a reader can tell a metric that
does not apply (``null`` alone) from one that came out infinite.

>>> print(dumps({"metrics": {"itse": float("inf"), "iae": 0.5}}, indent=None))
{"metrics": {"itse": null, "iae": 0.5}, "non_finite": {"metrics.itse": "inf"}}
"""

from __future__ import annotations

import json
import math
from typing import Any


def clean(obj, path: str = "", found: dict | None = None) -> Any:
    """``obj`` with every non-finite float replaced by None; ``found`` collects
    ``{dotted path: "nan" | "inf" | "-inf"}``."""
    found = {} if found is None else found
    if isinstance(obj, float) and not math.isfinite(obj):
        found[path] = repr(obj)
        return None
    if isinstance(obj, dict):
        return {k: clean(v, f"{path}.{k}" if path else str(k), found) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [clean(v, f"{path}[{i}]", found) for i, v in enumerate(obj)]
    return obj


def dumps(obj, indent: int | None = 2) -> str:
    """``obj`` as strict JSON (``allow_nan=False``), non-finite values as described."""
    found: dict = {}
    out = clean(obj, "", found)
    if found and isinstance(out, dict):
        out["non_finite"] = found
    return json.dumps(out, indent=indent, allow_nan=False)
