"""What a campaign runs: the axes of a sweep and the list of runs they span.

An axis is a configuration key and its values:

* a grid axis lists them (``plant.inertia_factor=0.5,1,2,4``) or spans them evenly
  (``controller.alpha=0.5:0.9:9``: 9 values from 0.5 to 0.9, ends included);
* a sampled axis is a range (``controller.lam=1e-7:1e-5``) from which ``samples`` points are
  drawn together over every sampled axis: a Latin hypercube (default), plain uniform
  random, or a scrambled Sobol sequence (``scipy.stats.qmc``, seeded). An integer key
  takes the integers of its range with equal probability.

The runs are the product of the grid axes (first axis slowest), times the samples, times
the seeds: run ``i`` is point ``i // seeds``, repeat ``i % seeds``. With ``seeds`` given,
each run's gyro-noise seed is derived from the base seed and the run index alone
(:func:`run_seed`), so a run is the same whichever machine or order it runs in.

>>> spec = SweepSpec(grid=[grid_axis("plant.inertia_factor=0.5,1"),
...                        grid_axis("controller.alpha=0.6:0.8:3")])
>>> runs_of(spec)[1].values
{'plant.inertia_factor': 0.5, 'controller.alpha': 0.7}
>>> len(runs_of(spec))
6
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field

import numpy as np

from gpcemu.campaigns.limits import (
    AXIS_POINTS_MAX,
    MAX_RUNS,
    RUNS_DEFAULT_MAX,
    SAMPLERS,
    SAMPLES_MAX,
    SEEDS_MAX,
)
from gpcemu.core.config import SPECS, load_toml, parse_value
from gpcemu.core.key_spec import is_int, is_real
from gpcemu.core.schema import SEED_MAX
from gpcemu.output.errors import ConfigError


@dataclass(frozen=True)
class Axis:
    """One swept key: its grid values, or the range ``(lo, hi)`` it is sampled from."""

    key: str
    values: tuple = ()
    lo: float = 0.0
    hi: float = 0.0


@dataclass
class SweepSpec:
    """The axes, the samples and the seeds of a sweep."""

    grid: list[Axis] = field(default_factory=list)
    sampled: list[Axis] = field(default_factory=list)
    samples: int = 0
    sampler: str = "lhs"
    seeds: int = 0  # 0: every run keeps the base configuration's gyro seed
    max_runs: int = RUNS_DEFAULT_MAX
    base_seed: int = 1

    def to_dict(self) -> dict:
        return {
            "grid": {a.key: list(a.values) for a in self.grid},
            "sampled": {a.key: [a.lo, a.hi] for a in self.sampled},
            "samples": self.samples,
            "sampler": self.sampler,
            "seeds": self.seeds,
            "base_seed": self.base_seed,
        }


@dataclass(frozen=True)
class RunSpec:
    """One run: its index, the values it sets and its seed (None: the base's)."""

    index: int
    point: int
    repeat: int
    values: dict
    seed: int | None


def _key(key: str, what: str) -> str:
    key = key.strip()
    if key not in SPECS:
        raise ConfigError(f"{what} key '{key}' is not a config key (allowed: section.name)")
    if SPECS[key].kind is list:
        raise ConfigError(f"{what} key '{key}' is a list (allowed: a number or choice key)")
    return key


def _split(text: str, what: str) -> tuple[str, str]:
    if "=" not in text:
        raise ConfigError(f"{what} '{text}' (allowed: KEY=VALUES)")
    k, v = text.split("=", 1)
    return _key(k, what), v.strip()


def _linear(key: str, a: float, b: float, n: int, what: str) -> tuple:
    if n < 2 or n > AXIS_POINTS_MAX:
        raise ConfigError(f"{what} '{key}' has {n} points (allowed: 2 to {AXIS_POINTS_MAX})")
    vals = np.linspace(a, b, n)
    if SPECS[key].kind is int:
        if not all(float(v).is_integer() for v in vals):
            raise ConfigError(
                f"{what} '{key}={a:g}:{b:g}:{n}' gives non-integer values "
                f"(allowed: a range whose points are integers for an integer key)"
            )
        return tuple(int(v) for v in vals)
    return tuple(float(v) for v in vals)


def grid_axis(text: str, what: str = "--grid") -> Axis:
    """``KEY=v1,v2,...`` or ``KEY=start:stop:num``."""
    key, body = _split(text, what)
    if body.count(":") == 2 and "," not in body:
        try:
            a, b, n = (float(x) for x in body.split(":"))
        except ValueError:
            raise ConfigError(f"{what} '{text}' (allowed: KEY=start:stop:num)") from None
        if not (math.isfinite(a) and math.isfinite(b) and n.is_integer()):
            raise ConfigError(f"{what} '{text}' (allowed: finite ends and a whole number N)")
        return Axis(key, _linear(key, a, b, int(n), what))
    items = [x.strip() for x in body.split(",")]
    if not all(items):
        raise ConfigError(f"{what} '{text}' has an empty value (allowed: KEY=v1,v2,...)")
    return Axis(key, tuple(parse_value(x) for x in items))


def sampled_axis(text: str, what: str = "--sample") -> Axis:
    """``KEY=lo:hi``."""
    key, body = _split(text, what)
    try:
        lo, hi = (float(x) for x in body.split(":"))
    except ValueError:
        raise ConfigError(f"{what} '{text}' (allowed: KEY=lo:hi)") from None
    if SPECS[key].kind not in (int, float) or not (math.isfinite(lo) and math.isfinite(hi)):
        raise ConfigError(f"{what} '{text}' (allowed: a numeric key and a finite range)")
    if not lo < hi:
        raise ConfigError(f"{what} '{text}' (allowed: lo < hi)")
    if SPECS[key].kind is int and not (lo.is_integer() and hi.is_integer()):
        raise ConfigError(f"{what} '{text}' (allowed: integer ends for an integer key)")
    return Axis(key, lo=lo, hi=hi)


def _table(v, what: str) -> dict:
    if not isinstance(v, dict):
        raise ConfigError(f"{what} = {v!r} (allowed: a [table])")
    return v


def _flat(d: dict, what: str, prefix: str = "") -> dict:
    """The table's keys as ``section.name``, however spelled (``"plant.x" = ...`` or
    ``[grid.plant] x = ...``); a key spelled twice is refused, never overwritten."""
    out = {}
    for k, v in _table(d, what).items():
        name = f"{prefix}{k}"
        if isinstance(v, dict) and not ({"start", "stop", "num"} <= v.keys()):
            inner = _flat(v, what, name + ".")
        else:
            inner = {name: v}
        for n, x in inner.items():
            if n in out:
                raise ConfigError(f"{what}: '{n}' is given twice (allowed: once, in one spelling)")
            out[n] = x
    return out


def _span(key: str, v: dict, what: str) -> tuple:
    """A ``{start, stop, num}`` axis, its fields typed as declared."""
    if set(v) != {"start", "stop", "num"}:
        raise ConfigError(f"{what}: grid '{key}' (allowed: a list or {{start, stop, num}})")
    a, b, n = v["start"], v["stop"], v["num"]
    if not (is_real(a) and is_real(b) and math.isfinite(a) and math.isfinite(b)):
        raise ConfigError(f"{what}: grid '{key}' start and stop (allowed: finite numbers)")
    if not is_int(n):
        raise ConfigError(f"{what}: grid '{key}' num = {n!r} (allowed: a whole number)")
    return _linear(key, float(a), float(b), int(n), what)


def read_sweep_file(path: str) -> SweepSpec:
    """A TOML sweep file: ``[grid]`` (key = [values] or {start, stop, num}),
    ``[samples]`` (n, method, key = [lo, hi]), ``[seeds]`` (n, base)."""
    try:
        data = load_toml(path)
    except ConfigError as exc:
        raise ConfigError(str(exc).replace("config file", "sweep file", 1)) from None
    where = f"sweep file '{path}'"
    unknown = set(data) - {"grid", "samples", "seeds"}
    if unknown:
        raise ConfigError(
            f"{where}: section '{sorted(unknown)[0]}' (allowed: grid, samples, seeds)"
        )
    spec = SweepSpec()
    for k, v in _flat(data.get("grid", {}), f"{where}: grid").items():
        key = _key(k, where)
        if isinstance(v, dict):
            spec.grid.append(Axis(key, _span(key, v, where)))
        elif isinstance(v, list) and v:
            spec.grid.append(Axis(key, tuple(v)))
        else:
            raise ConfigError(f"{where}: grid '{k}' (allowed: a list or {{start, stop, num}})")
    smp = dict(_table(data.get("samples", {}), f"{where}: samples"))
    spec.samples = _whole(smp.pop("n", 0), f"{where}: samples n")
    spec.sampler = smp.pop("method", "lhs")
    if not isinstance(spec.sampler, str):
        raise ConfigError(f"{where}: samples method (allowed: {', '.join(SAMPLERS)})")
    for k, v in _flat(smp, f"{where}: samples").items():
        if not (isinstance(v, list) and len(v) == 2):
            raise ConfigError(f"{where}: samples '{k}' (allowed: [lo, hi])")
        spec.sampled.append(sampled_axis(f"{k}={v[0]}:{v[1]}", where))
    seeds = data.get("seeds", {})
    if not isinstance(seeds, dict) or set(seeds) - {"n", "base"}:
        raise ConfigError(f"{where}: seeds (allowed: a table of n and base)")
    spec.seeds = _whole(seeds.get("n", 0), f"{where}: seeds n")
    if "base" in seeds:
        spec.base_seed = _whole(seeds["base"], f"{where}: seeds base")
    return spec


def _whole(v, what: str) -> int:
    if isinstance(v, bool) or not isinstance(v, int):
        raise ConfigError(f"{what} = {v!r} (allowed: a whole number)")
    return v


def check(spec: SweepSpec) -> None:
    """Refuse a sweep that is empty, repeats a key or is too large."""
    keys = [a.key for a in spec.grid + spec.sampled]
    dup = {k for k in keys if keys.count(k) > 1}
    if dup:
        raise ConfigError(f"sweep key '{sorted(dup)[0]}' is swept twice (allowed: once)")
    if spec.sampler not in SAMPLERS:
        raise ConfigError(f"--sampler '{spec.sampler}' (allowed: {', '.join(SAMPLERS)})")
    if spec.sampled and spec.samples < 1:
        raise ConfigError("--sample needs --samples N (allowed: N >= 1)")
    if spec.samples and not spec.sampled:
        raise ConfigError("--samples needs at least one --sample KEY=lo:hi")
    if not 0 <= spec.samples <= SAMPLES_MAX:
        raise ConfigError(f"samples {spec.samples} (allowed: 0 to {SAMPLES_MAX})")
    if not 0 <= spec.seeds <= SEEDS_MAX:
        raise ConfigError(f"seeds {spec.seeds} (allowed: 0 to {SEEDS_MAX})")
    if not 0 <= spec.base_seed <= SEED_MAX:
        raise ConfigError(f"seed {spec.base_seed} (allowed: 0 to {SEED_MAX})")
    if not keys:
        raise ConfigError("a sweep needs an axis (allowed: --grid, --sample or a sweep file)")
    if spec.seeds and "gyro.seed" in keys:
        raise ConfigError(
            "sweep key 'gyro.seed' is swept while --seeds derives the seeds (allowed: one of them)"
        )
    n = math.prod(len(a.values) for a in spec.grid) * max(spec.samples, 1) * max(spec.seeds, 1)
    if n > spec.max_runs:
        raise ConfigError(
            f"the sweep has {n} runs (allowed: at most {spec.max_runs}; --max-runs N lifts "
            f"it, up to {MAX_RUNS})"
        )


def _samples(spec: SweepSpec) -> list[dict]:
    if not spec.sampled:
        return [{}]
    from scipy.stats import qmc  # only a sampled sweep pays for it

    d = len(spec.sampled)
    if spec.sampler == "lhs":
        u = qmc.LatinHypercube(d=d, rng=np.random.default_rng(spec.base_seed)).random(spec.samples)
    elif spec.sampler == "sobol":
        u = qmc.Sobol(d=d, rng=np.random.default_rng(spec.base_seed)).random(spec.samples)
    else:
        u = np.random.default_rng(spec.base_seed).random((spec.samples, d))
    out = []
    for row in u:
        point = {}
        for a, x in zip(spec.sampled, row):
            if SPECS[a.key].kind is int:
                n = int(a.hi - a.lo) + 1
                point[a.key] = int(a.lo) + min(int(x * n), n - 1)
            else:
                point[a.key] = float(a.lo + x * (a.hi - a.lo))
        out.append(point)
    return out


def run_seed(base_seed: int, index: int) -> int:
    """The gyro seed of run ``index``: a 32-bit word of numpy's ``SeedSequence`` of
    ``(base_seed, index)``, so that repeats are independent streams."""
    return int(np.random.SeedSequence([base_seed, index]).generate_state(1)[0])


def runs_of(spec: SweepSpec) -> list[RunSpec]:
    """Every run of ``spec``, by index."""
    check(spec)
    grid = itertools.product(*(tuple((a.key, v) for v in a.values) for a in spec.grid))
    samples = _samples(spec)
    points = [dict(g) | s for g in grid for s in samples]
    reps = max(spec.seeds, 1)
    return [
        RunSpec(
            i,
            i // reps,
            i % reps,
            points[i // reps],
            run_seed(spec.base_seed, i) if spec.seeds else None,
        )
        for i in range(len(points) * reps)
    ]
