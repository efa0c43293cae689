"""Every command-line option declared once: its type, its range, its default, its help.

An :class:`Opt` builds its argparse argument: the type checks the range (a bad value is
one line naming the option and what is allowed, exit 2), and the help text states the
range and the default from the same numbers, so that help, validation and the README
cannot disagree. Commands share options by name (:data:`OPTS`).

>>> OPTS["--repeats"].help_text()
'runs per figure (min and median are kept): 1 to 100 (default 5)'
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from gpcemu.campaigns.limits import (
    MAX_RUNS,
    RUNS_DEFAULT_MAX,
    SAMPLERS,
    SAMPLES_MAX,
    SEEDS_MAX,
    WORKERS_MAX,
)
from gpcemu.core.limits import CHECK_STEPS_MAX
from gpcemu.core.schema import INT_DIGITS_MAX, MONTH_S, PLANTS, PRESETS, SEED_MAX, Config
from gpcemu.fpga.limits import PERIODS_MAX, PERIODS_MIN
from gpcemu.output.errors import ConfigError
from gpcemu_emulator.names import CONTROLLERS, SCENARIOS


class UsageError(ConfigError):
    """Bad use of the command line itself (a path, a combination of options)."""


@dataclass(frozen=True)
class Opt:
    """One option: ``kind`` int, float, str or bool (a flag); ``lo``/``hi`` its range;
    ``choices`` for a word; ``repeat`` for an option given again and again."""

    flag: str
    help: str
    kind: Callable[[str], Any] = str
    default: Any = None
    lo: float | None = None
    hi: float | None = None
    choices: tuple[str, ...] = ()
    metavar: str | None = None
    repeat: bool = False
    required: bool = False
    dest: str | None = None
    config_key: str = ""  # without a default of its own: the configuration's value

    def allowed(self) -> str:
        if self.choices:
            return ", ".join(self.choices)
        if self.lo is not None and self.hi is not None:
            lo, hi = (_fmt(self.lo), _fmt(self.hi))
            if self.hi == SEED_MAX:
                hi = "2^32 - 1"
            return f"{lo} to {hi}"
        return ""

    def help_text(self) -> str:
        parts = [self.help]
        if self.allowed():
            parts[0] += f": {self.allowed()}"
        if self.default is not None and self.kind is not bool and not self.repeat:
            parts.append(f"(default {_fmt(self.default)})")
        elif self.config_key:
            sec, k = self.config_key.split(".")
            parts.append(
                f"(default: the configuration's {self.config_key}, "
                f"{_fmt(getattr(getattr(Config(), sec), k))} built in)"
            )
        return " ".join(parts)

    def parse(self, text: str):
        """The value of ``text``; outside the option's range, an
        ``argparse.ArgumentTypeError`` naming the option (one line, exit 2)."""
        what = f"{self.flag} {text!r}" if not text.strip() else f"{self.flag} {text}"
        kind = {_int: "an integer", _float: "a number"}.get(self.kind, "text")
        try:
            v = self.kind(text)
        except (ValueError, OverflowError):
            raise argparse.ArgumentTypeError(
                f"{what} (allowed: {self.allowed() or kind})"
            ) from None
        bad = (
            (isinstance(v, float) and not math.isfinite(v))
            or (self.choices and v not in self.choices)
            or (self.lo is not None and v < self.lo)
            or (self.hi is not None and v > self.hi)
        )
        if bad:
            raise argparse.ArgumentTypeError(f"{what} (allowed: {self.allowed()})")
        return v

    def add(self, parser: argparse.ArgumentParser) -> None:
        kw: dict[str, Any] = {"help": self.help_text()}
        if self.dest:
            kw["dest"] = self.dest
        if self.kind is bool:
            parser.add_argument(self.flag, action="store_true", **kw)
            return
        kw.update(type=self.parse, metavar=self.metavar, required=self.required)
        if self.repeat:
            kw.update(action="append", default=[])
        else:
            kw["default"] = self.default
        parser.add_argument(self.flag, **kw)


def _fmt(v) -> str:
    if isinstance(v, float):
        return format(v, "g")
    return str(v)


def _int(text: str) -> int:
    if len(text.strip()) > INT_DIGITS_MAX:
        raise ValueError(text)
    return int(text)


def _float(text: str) -> float:
    if len(text.strip()) > 40:
        raise ValueError(text)
    return float(text)


_LIST = [
    Opt("--preset", "controller preset", choices=tuple(PRESETS)),
    Opt(
        "--config",
        "TOML configuration file, or the name of one gpcemu ships",
        metavar="FILE.toml",
    ),
    Opt(
        "--set",
        "override, e.g. controller.alpha=0.8",
        metavar="KEY=VALUE",
        repeat=True,
        dest="overrides",
    ),
    Opt("--json", "one JSON object on stdout", kind=bool),
    Opt("--scenario", "the scenario", choices=tuple(SCENARIOS), config_key="scenario.name"),
    Opt("--controller", "the firmware", choices=tuple(CONTROLLERS), config_key="sim.controller"),
    Opt("--plant", "the plant", choices=tuple(PLANTS), config_key="sim.plant"),
    Opt("--duration", "run length in seconds", kind=_float, metavar="S", lo=0.0, hi=MONTH_S),
    Opt(
        "--workers",
        "local Dask workers (0: in this process)",
        kind=_int,
        metavar="N",
        lo=0,
        hi=WORKERS_MAX,
    ),
    Opt("--scheduler", "run on this Dask cluster instead", metavar="tcp://HOST:PORT"),
    Opt("--batch", "runs per task", kind=_int, metavar="N", lo=1, hi=100_000),
    Opt("--resume", "finish an interrupted campaign", kind=bool),
    Opt("--fresh", "discard an interrupted campaign's rows", kind=bool),
    Opt("--no-progress", "no progress bar on stderr", kind=bool),
    Opt(
        "--dashboard",
        "serve the embedded cluster's Dask dashboard on a free loopback port (needs bokeh)",
        kind=bool,
    ),
    Opt(
        "--max-runs",
        "the most runs a sweep may span (lift it knowingly: validation alone takes about "
        "half a millisecond a run)",
        kind=_int,
        metavar="N",
        lo=1,
        hi=MAX_RUNS,
        default=RUNS_DEFAULT_MAX,
    ),
    Opt(
        "--seeds",
        "gyro-noise seeds per point",
        kind=_int,
        metavar="N",
        lo=0,
        hi=SEEDS_MAX,
        default=0,
    ),
    Opt("--samples", "sampled points", kind=_int, metavar="N", lo=0, hi=SAMPLES_MAX, default=0),
    Opt("--sampler", "how --sample axes are drawn", choices=SAMPLERS),
    Opt("--trials", "trials of the study", kind=_int, metavar="N", lo=1, hi=100_000, default=200),
    Opt(
        "--max-overshoot",
        "the constraint on the overshoot, percent",
        kind=_float,
        metavar="PCT",
        lo=0.0,
        hi=1000.0,
        default=2.0,
    ),
    Opt("--aggregate", "over the robustness set", choices=("worst", "mean"), default="worst"),
    Opt(
        "--check-steps",
        "also run N steps of firmware vs float64 reference from the same "
        "state and report the largest difference against the bound",
        kind=_int,
        metavar="N",
        lo=0,
        hi=CHECK_STEPS_MAX,
        default=0,
    ),
    Opt(
        "--seconds",
        "simulated seconds per loop run",
        kind=_float,
        metavar="S",
        lo=0.01,
        hi=600.0,
        default=20.0,
    ),
    Opt(
        "--repeats",
        "runs per figure (min and median are kept)",
        kind=_int,
        metavar="N",
        lo=1,
        hi=100,
        default=5,
    ),
    Opt(
        "--no-targets",
        "skip the cycle method's check on the AVR in simavr (about two minutes)",
        kind=bool,
    ),
    Opt(
        "--avr-vectors",
        "vectors of each bundle the AVR check runs, its first N (default: every vector of "
        "the clamp bundles, the first 300 of the constrained one)",
        kind=_int,
        metavar="N",
        lo=1,
        hi=1_000_000,
        default=None,
    ),
    Opt(
        "--campaign-runs",
        "1 s runs of the sweep-throughput figure (0: skip it)",
        kind=_int,
        metavar="N",
        lo=0,
        hi=100_000,
        default=400,
    ),
    Opt(
        "--periods",
        "carrier periods the bundle's co-simulation runs",
        kind=_int,
        metavar="N",
        lo=PERIODS_MIN,
        hi=PERIODS_MAX,
        default=10_000,
    ),
    Opt(
        "--steps",
        "steps in all",
        kind=_int,
        metavar="N",
        lo=1000,
        hi=100_000_000,
        default=1_000_000,
    ),
    Opt(
        "--prove",
        "also prove with Frama-C EVA that gpc_step has no run-time error "
        "(16-bit and 64-bit machine models)",
        kind=bool,
    ),
]
OPTS: dict[str, Opt] = {o.flag: o for o in _LIST}
"""The options by flag."""


def seed(help: str, default: int | None) -> Opt:
    """A seed option: 0 to 2^32 - 1 (the schema's range for seeds)."""
    return Opt("--seed", help, kind=_int, metavar="S", lo=0, hi=SEED_MAX, default=default)


def out(help: str, default: str | None = None, required: bool = False) -> Opt:
    """An ``--out DIR`` option."""
    return Opt("--out", help, metavar="DIR", default=default, required=required)


def with_default(flag: str, default) -> Opt:
    """A shared option with a command's own default."""
    o = OPTS[flag]
    return Opt(**{**o.__dict__, "default": default})


def add(parser: argparse.ArgumentParser, *opts: Opt | str) -> None:
    """Add options (an :class:`Opt` or the flag of a shared one) to ``parser``."""
    for o in opts:
        (OPTS[o] if isinstance(o, str) else o).add(parser)


COMMON = ("--preset", "--config", "--set", "--json")
BASE = ("--scenario", "--controller", "--plant", "--duration")
CAMPAIGN = (
    "--workers",
    "--scheduler",
    "--batch",
    "--resume",
    "--fresh",
    "--no-progress",
    "--dashboard",
)
