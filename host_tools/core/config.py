"""Configuration: the paper's defaults, presets, TOML files and ``--set`` overrides.

Resolution order: built-in defaults (the paper's system), then a preset, then a TOML
file, then ``--set section.key=value`` overrides. Every key is declared once, with its
type and range, in :mod:`gpcemu.core.schema`; :func:`validate` checks every key against
that, and nothing more: the rules between keys and what the emulator computes from them
are the plan's (:func:`gpcemu.core.plan.plan`, the one front door of every run, bundle
and row). A bad value raises :class:`ConfigError` with a one-line
message that names the key and what is allowed. Input is bounded before it is read: a
file of at most 1 MiB, integer literals of at most 30 digits, arrays nested at most 4
deep, a ``--set`` value that is one TOML value on one line.

Examples
--------
>>> cfg = resolve(preset="conventional", overrides=["controller.alpha=0.8"])
>>> cfg.controller.alpha, cfg.controller.correction
(0.8, 'none')
>>> resolve(overrides=["plant.gian=0.05"])  # doctest: +ELLIPSIS
Traceback (most recent call last):
...
gpcemu.output.errors.ConfigError: unknown config key 'plant.gian' in --set (allowed in ...)
>>> resolve(overrides=["pwm.modulation='tripolar'"])
Traceback (most recent call last):
...
gpcemu.output.errors.ConfigError: config key 'pwm.modulation' = 'tripolar' (allowed: ...)
"""

from __future__ import annotations

import copy
import dataclasses
import os
import re
import tomllib
from pathlib import Path
from typing import Any

import numpy as np

from gpcemu.core.key_spec import KeySpec, bad, is_int, is_real
from gpcemu.core.schema import (
    CONFIG_FILE_MAX_BYTES,
    DEFAULT_DURATION_S,
    INT_DIGITS_MAX,
    MONTH_S,
    NESTING_MAX,
    PLANTS,
    PRESETS,
    SEED_MAX,
    SPECS,
    Config,
    ControllerConfig,
    dump_toml,
    duration_s,
    eps_weights,
    q_weights,
)
from gpcemu.output.errors import ConfigError

__all__ = [
    "DEFAULT_DURATION_S",
    "MONTH_S",
    "PLANTS",
    "PRESETS",
    "SEED_MAX",
    "SPECS",
    "Config",
    "ConfigError",
    "ControllerConfig",
    "KeySpec",
    "dump_toml",
    "duration_s",
    "eps_weights",
    "load_toml",
    "parse_value",
    "q_weights",
    "resolve",
    "validate",
    "with_values",
]

_LONG_INT = re.compile(r"(?<![.\d_])\d[\d_]{" + str(INT_DIGITS_MAX) + r",}(?![\d_]*[.eE])")


def _set(cfg: Config, name: str, value, source: str = "") -> None:
    where = f" in {source}" if source else ""
    if not isinstance(name, str):
        raise ConfigError(f"config key {name!r}{where} is not a name (allowed: 'section.key')")
    parts = name.split(".")
    sections = [f.name for f in dataclasses.fields(Config)]
    if len(parts) != 2 or parts[0] not in sections:
        raise ConfigError(
            f"unknown config key '{name}'{where} (allowed sections: "
            f"{', '.join(sections)}; keys are section.name)"
        )
    if name not in SPECS:
        names = sorted(k.split(".")[1] for k in SPECS if k.startswith(parts[0] + "."))
        raise ConfigError(
            f"unknown config key '{name}'{where} (allowed in [{parts[0]}]: {', '.join(names)})"
        )
    setattr(getattr(cfg, parts[0]), parts[1], _coerce(SPECS[name], value, where))


def _number(v) -> bool:
    """A number a key can hold: not a bool, an integer within 64 bits (Python's or
    numpy's scalars alike)."""
    if not is_real(v):
        return False
    return not (is_int(v) and abs(int(v)) >= 2**63)


def _plain_value(v: Any) -> Any:
    """numpy's scalars and 1-D arrays as Python's numbers and lists (what a key holds)."""
    if isinstance(v, np.ndarray) and v.ndim == 1:
        return [_plain_value(x) for x in v.tolist()]
    if isinstance(v, np.generic):
        return v.item()
    return v


def _coerce(spec: KeySpec, value: Any, where: str):
    value = _plain_value(value)
    kind = spec.kind
    if kind is float and _number(value):
        return float(value)
    if kind is int and _number(value) and (isinstance(value, int) or value.is_integer()):
        return int(value)
    if kind is str and isinstance(value, str):
        return str(value)
    if kind is list and isinstance(value, list) and all(_number(v) for v in value):
        return [float(v) for v in value]
    raise bad(spec.name, value, spec.describe(), where)


class _Syntax(ConfigError):
    """Text that is not TOML."""


def _depth(v) -> int:
    if isinstance(v, list):
        return 1 + max((_depth(x) for x in v), default=0)
    if isinstance(v, dict):
        return 1 + max((_depth(x) for x in v.values()), default=0)
    return 0


def _loads(text: str, what: str) -> dict:
    """``tomllib.loads`` with the input bounded: long integer literals and deep nesting
    are refused before or while parsing, never a Python error."""
    if _LONG_INT.search(text):
        raise ConfigError(
            f"{what}: an integer literal of more than {INT_DIGITS_MAX} digits "
            f"(allowed: the ranges of the keys)"
        )
    try:
        data = tomllib.loads(text)
    except RecursionError:
        raise ConfigError(f"{what}: arrays nested more than {NESTING_MAX} deep") from None
    except ValueError as exc:  # TOMLDecodeError, or a literal Python cannot convert
        raise _Syntax(f"{what}: TOML syntax error: {str(exc).splitlines()[0]}") from None
    if _depth(data) > NESTING_MAX + 1:
        raise ConfigError(f"{what}: arrays nested more than {NESTING_MAX} deep")
    return data


def _parse_value(text: str, name: str = ""):
    """A ``--set`` value: one TOML value on one line (number, string, list); text that is
    not TOML is taken as a bare string (a choice written without quotes)."""
    what = f"--set {name}={text!r}" if name else f"--set value {text!r}"
    if not text.isprintable():
        raise ConfigError(
            f"{what} holds a line break or a control character "
            f"(allowed: one TOML value on one line)"
        )
    try:
        data = _loads(f"v = {text}", what)
    except _Syntax:
        return text
    if list(data) != ["v"]:
        raise ConfigError(f"{what} (allowed: one TOML value)")
    return data["v"]


SHIPPED_DIR = Path(__file__).resolve().parents[1] / "configs"
"""The configurations gpcemu ships (in the package, so an installed gpcemu has them):
``hardware`` (the paper's hardware runs: a fibre-optic gyro and a bridge's dead band) and
``paper`` (every key at its default). The checkout's ``configs/`` links to them."""
SHIPPED: dict[str, Path] = {p.stem: p for p in sorted(SHIPPED_DIR.glob("*.toml"))}


def config_path(name: str) -> str:
    """Where ``--config NAME`` reads: the file ``NAME``; or, when no such file exists and
    ``NAME`` is the name of a shipped configuration (:data:`SHIPPED`), that one.

    >>> Path(config_path("hardware")).name
    'hardware.toml'
    """
    if name in SHIPPED and not os.path.lexists(name):
        return str(SHIPPED[name])
    return name


def load_toml(path: str) -> dict:
    """Read a TOML file of at most 1 MiB (``path`` as :func:`config_path` reads it); a
    missing, unreadable, oversized or malformed file raises :class:`ConfigError`."""
    shipped = ", ".join(SHIPPED)
    path = config_path(path)
    try:
        with open(path, "rb") as fh:
            data = fh.read(CONFIG_FILE_MAX_BYTES + 1)
        if len(data) > CONFIG_FILE_MAX_BYTES:
            raise ConfigError(f"config file '{path}' is larger than 1 MiB (allowed: a TOML file)")
        return _loads(data.decode("utf-8"), f"config file '{path}'")
    except FileNotFoundError:
        raise ConfigError(
            f"config file '{path}' not found (allowed: a TOML file, or a configuration "
            f"gpcemu ships: {shipped})"
        ) from None
    except IsADirectoryError:
        raise ConfigError(f"config file '{path}' is a directory (allowed: a TOML file)") from None
    except PermissionError:
        raise ConfigError(f"config file '{path}' cannot be read (permission denied)") from None
    except OSError as exc:
        raise ConfigError(f"config file '{path}' cannot be read ({exc.strerror})") from None
    except UnicodeDecodeError:
        raise ConfigError(
            f"config file '{path}' is not UTF-8 text (allowed: a TOML file)"
        ) from None


def resolve(
    preset: str | None = None,
    config_file: str | None = None,
    overrides: list[str] | None = None,
    flags: dict | None = None,
) -> Config:
    """Build and validate a configuration (defaults < preset < file < --set < flags)."""
    cfg = Config()
    file_data = load_toml(config_file) if config_file else {}
    file_preset = file_data.pop("preset", None)
    if file_preset is not None and not isinstance(file_preset, str):
        raise ConfigError(
            f"config file '{config_file}': preset is not a name (allowed: {', '.join(PRESETS)})"
        )
    name = preset or file_preset or "proposed"
    if name not in PRESETS:
        raise ConfigError(f"unknown preset '{name}' (allowed: {', '.join(PRESETS)})")
    for sec, values in PRESETS[name].items():
        for k, v in values.items():
            _set(cfg, f"{sec}.{k}", v)
    for sec, values in file_data.items():
        if not isinstance(values, dict):
            raise ConfigError(
                f"config file '{config_file}': '{sec}' is not a [section] "
                f"(allowed top level: preset and the sections)"
            )
        for k, v in values.items():
            _set(cfg, f"{sec}.{k}", v, source=f"'{config_file}'")
    for item in overrides or []:
        if "=" not in item:
            raise ConfigError(f"--set '{item}' (allowed: section.key=value)")
        k, text = item.split("=", 1)
        _set(cfg, k.strip(), _parse_value(text.strip(), k.strip()), source="--set")
    for k, v in (flags or {}).items():
        if v is not None:
            _set(cfg, k, v)
    validate(cfg)
    return cfg


def with_values(cfg: Config, values: dict, source: str = "") -> Config:
    """A validated copy of ``cfg`` with ``values`` (``section.name`` to value, each coerced
    as in a file) set; ``cfg`` is left as it was. A bad key or value raises
    :class:`ConfigError` naming ``source``."""
    if not isinstance(values, dict):
        raise ConfigError(
            f"values{' in ' + source if source else ''} is a {type(values).__name__} "
            f"(allowed: a dict of 'section.key' to value)"
        )
    out = copy.deepcopy(cfg)
    for k, v in values.items():
        _set(out, k, v, source=source)
    validate(out)
    return out


def parse_value(text: str, name: str = ""):
    """A value written on the command line for key ``name``: one TOML value (number,
    string, list), else the text as a string."""
    return _parse_value(text, name)


def validate(cfg: Config) -> None:
    """Check every key against its :class:`KeySpec`; raise :class:`ConfigError` on the
    first bad one. The rules between keys are the plan's (:func:`gpcemu.core.plan.rules`)."""
    for name, spec in SPECS.items():
        sec, k = name.split(".")
        v = getattr(getattr(cfg, sec), k)
        why = spec.problem(v)
        if why:
            raise bad(name, v, why)
