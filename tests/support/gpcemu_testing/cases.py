"""Cases and helpers several test files share: the generated key cases of the schema,
the step's shapes, the HDL bundles' configurations and the clean make they run in, a
campaign table's rows."""

from __future__ import annotations

import math
import os
import re
import shutil
import subprocess

import pytest

from gpcemu.campaigns.rows import MACHINE_COLUMNS
from gpcemu.campaigns.table import read_table
from gpcemu.core.schema import SPECS, Config

NAMED_KEY = re.compile(r"\b(" + "|".join(sorted({k.split(".")[0] for k in SPECS})) + r")\.")
ABSURD = ["1e300", "-1e300", "5e-324", "-5e-324", "1.7976931348623157e308", str(2**62), "-0.0"]
HUGE_LITERAL = "9" * 400
WRONG_TYPE = ['"text"', "true", "[[1.0]]", "{a = 1}"]
DEFAULTS = Config()


def toml_literal(v) -> str:
    if isinstance(v, str):
        return f'"{v}"'
    if isinstance(v, list):
        return "[" + ", ".join(toml_literal(x) for x in v) + "]"
    return repr(v)


def _near(spec, fast: bool) -> list[str]:
    """Values at and just beyond the range of a numeric key (of one element, for a list)."""
    lo, hi = spec.bounds()
    if spec.kind is int:
        return [str(x) for x in sorted({int(lo) - 1, int(lo), int(hi), int(hi) + 1, 0})]
    out = [lo, hi, math.nextafter(lo, -math.inf), math.nextafter(hi, math.inf)]
    if not fast:
        out += [0.0, lo * 0.999 if lo else -1e-9, hi * 1.001 if hi else 1e-9, (lo + hi) / 2]
    return [repr(float(x)) for x in out]


def key_cases(fast: bool) -> list[tuple[str, str]]:
    """``(key, TOML value)`` for every key of the schema."""
    cases = []
    for name, spec in SPECS.items():
        sec, k = name.split(".")
        if spec.choices:
            values = [toml_literal(c) for c in spec.choices] + ['"no-such-choice"', "1"]
        elif spec.kind is list:
            lo, hi = spec.length
            elem = _near(spec, fast) + ABSURD + ([] if fast else [HUGE_LITERAL])
            n = max(lo, 1)
            default = getattr(getattr(DEFAULTS, sec), k) or [1.0] * n
            values = [
                "[" + ", ".join([e, *(toml_literal(x) for x in default[1:])]) + "]" for e in elem
            ]
            values += ["[" + ", ".join(["1.0"] * (hi + 1)) + "]", "[]", '"text"']
        else:
            values = _near(spec, fast) + ABSURD + ([HUGE_LITERAL] + WRONG_TYPE if not fast else [])
        cases += [(name, v) for v in dict.fromkeys(values)]
    return cases


SHAPED_CONFIGS = [
    ("proposed", []),
    ("conventional", []),  # correction none
    ("proposed", ["controller.correction='current'"]),  # mode error
    ("proposed", ["controller.p=1"]),
    ("proposed", ["controller.p=16"]),
    ("proposed", ["model.discretization='zoh'"]),  # nb = 1
]
"""The step's shapes: each correction mode, the horizons' ends, ``nb = 1``."""

# Small counter periods keep 10^4 carrier periods to a million ticks per configuration.
HDL_CONFIGS = {
    "bipolar-zero": ["pwm.carrier_hz=1e6"],
    "unipolar-zero_period-db3": [
        "pwm.carrier_hz=1e6",
        "pwm.modulation='unipolar'",
        "pwm.load='zero_period'",
        "pwm.dead_band_ticks=3",
    ],
    "bipolar-zero_period-db5-28V": [
        "pwm.carrier_hz=1e6",
        "pwm.load='zero_period'",
        "pwm.dead_band_ticks=5",
        "pwm.bus_v=28.0",
    ],
    "unipolar-zero-db2-500kHz": [
        "pwm.carrier_hz=5e5",
        "pwm.modulation='unipolar'",
        "pwm.dead_band_ticks=2",
    ],
}

needs_sims = pytest.mark.skipif(
    shutil.which("iverilog") is None or shutil.which("verilator") is None,
    reason="needs iverilog and verilator (make setup-tools)",
)
VECTOR_CONFIGS = {k: HDL_CONFIGS[k] for k in ("bipolar-zero", "unipolar-zero_period-db3")}
CLEAN_ENV = {
    "PATH": "/usr/local/bin:/usr/bin:/bin",  # the simulators, not gpcemu's .venv
    "HOME": os.environ.get("HOME", "/tmp"),
}


def make_in(d, target: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        ["make", "-C", str(d), target],
        env=CLEAN_ENV,
        cwd="/",
        capture_output=True,
        text=True,
        timeout=900,
    )


def rows_of(out) -> list[dict]:
    """The table's rows without the machine columns (where and how fast a row ran)."""
    rows = read_table(os.path.join(out, "results.parquet")).to_pylist()
    return [{k: v for k, v in r.items() if k not in MACHINE_COLUMNS} for r in rows]


def same(a: list[dict], b: list[dict]) -> bool:
    """Value for value (NaN equal to NaN)."""

    def eq(x, y):
        return x == y or (
            isinstance(x, float) and isinstance(y, float) and math.isnan(x) and math.isnan(y)
        )

    return len(a) == len(b) and all(
        r.keys() == s.keys() and all(eq(r[k], s[k]) for k in r) for r, s in zip(a, b)
    )
