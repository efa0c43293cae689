"""gpcemu as a library: the few calls a notebook, a script or a user's own pytest needs.

Every call takes a :class:`~gpcemu.core.schema.Config` built by :func:`config` (a preset,
a TOML file and a dict of the same dotted keys as ``--set``), and refuses bad input the
way the command line does: a :class:`~gpcemu.core.schema.ConfigError` whose message names
the key and what is allowed. Nothing here parses a command line.

The same door as the command line's: a ``Config`` is checked again, whole, by every call
that runs it (a field edited after :func:`config` out of its range, or to a choice that
does not exist, is refused as ``--set`` refuses it), and every other argument is declared
once (:data:`ARGS`: its type, its range, its meaning) and refused with a ``ConfigError``
naming it. numpy's scalars are numbers like any other.

>>> from host_tools import api
>>> cfg = api.config("proposed", values={"plant.inertia_factor": 2.0})
>>> run = api.simulate(cfg)
>>> run.traces["rate_meas_dps"].shape, run.traces["code"].dtype.kind
((300,), 'f')
>>> run.metrics["overshoot_pct"] < 25.0
True
>>> run.table().num_rows == run.traces["t_s"].size
True
>>> api.config(values={"controller.p": 0})
Traceback (most recent call last):
    ...
gpcemu.output.errors.ConfigError: config key 'controller.p' = 0 (allowed: an integer from 1 to 16)
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from gpcemu.campaigns.limits import SEEDS_MAX, WORKERS_MAX
from gpcemu.core.config import resolve, with_values
from gpcemu.core.key_spec import is_int
from gpcemu.core.limits import CHECK_STEPS_MAX
from gpcemu.core.plan import rules
from gpcemu.core.schema import SEED_MAX, Config
from gpcemu.fpga.limits import PERIODS_MAX, PERIODS_MIN
from gpcemu.output.errors import ConfigError

__all__ = [
    "Config",
    "ConfigError",
    "Result",
    "codegen",
    "config",
    "firmware_against_reference",
    "hdl",
    "simulate",
    "sweep",
    "with_fixed_point",
]


@dataclass(frozen=True)
class Arg:
    """One argument of the API: an integer from ``lo`` to ``hi``; ``none``: None allowed
    too (what it then means is said in ``meaning``)."""

    lo: int
    hi: int
    meaning: str
    none: bool = False


ARGS: dict[str, Arg] = {
    "steps": Arg(1, CHECK_STEPS_MAX, "steps of the firmware-against-reference check"),
    "seed": Arg(0, SEED_MAX, "a seed of numpy's generators"),
    "periods": Arg(PERIODS_MIN, PERIODS_MAX, "carrier periods of the HDL co-simulation"),
    "seeds": Arg(0, SEEDS_MAX, "gyro-noise seeds per point (0: the base's seed)"),
    "workers": Arg(0, WORKERS_MAX, "0: in this process; None: one worker a core", none=True),
}
"""Every argument of the calls below but the configuration and the paths; each range is
the one its owner declares, the command line's too."""


def _arg(call: str, name: str, value: Any) -> Any:
    a = ARGS[name]
    if value is None and a.none:
        return None
    if value is None or not is_int(value) or not a.lo <= value <= a.hi:
        extra = " or None" if a.none else ""
        raise ConfigError(
            f"api.{call}: {name} = {value!r} (allowed: an integer from {a.lo} to {a.hi}{extra}; "
            f"{a.meaning})"
        )
    return int(value)


def _config(call: str, cfg) -> Config:
    """``cfg`` checked again, whole, as the command line checks what it runs."""
    if not isinstance(cfg, Config):
        raise ConfigError(
            f"api.{call}: the configuration is a {type(cfg).__name__} "
            f"(allowed: a Config from api.config)"
        )
    return rules(cfg)


def _path(call: str, name: str, value) -> str:
    import os

    if not isinstance(value, (str, os.PathLike)) or not str(value):
        raise ConfigError(f"api.{call}: {name} = {value!r} (allowed: a folder path)")
    return str(value)


def config(
    preset: str | None = None, file: str | None = None, values: dict[str, Any] | None = None
) -> Config:
    """A validated configuration: the defaults (the paper's system), then ``preset``, then
    the TOML ``file``, then ``values`` (``{"controller.p": 8, ...}``, the keys of
    ``--set``).

    Raises
    ------
    ConfigError
        A key or value that is not allowed, named with what is.

    Examples
    --------
    >>> config(values={"controller.alpha": 0.8}).controller.alpha
    0.8
    """
    for name, v in (("preset", preset), ("file", file)):
        if v is not None and not isinstance(v, str):
            raise ConfigError(f"api.config: {name} = {v!r} (allowed: a name, or None)")
    cfg = resolve(preset, file)
    return rules(with_values(cfg, values, source="api.config") if values is not None else cfg)


@dataclass
class Result:
    """One run: ``metrics`` (as ``gpcemu simulate --json`` prints them) and ``traces``
    (numpy arrays at the control rate, units in their names: ``t_s``, ``rate_meas_dps``,
    ``code``, ...)."""

    config: Config
    metrics: dict
    traces: dict[str, np.ndarray]

    def table(self):
        """The traces as one Arrow table (pandas: ``.to_pandas()``; polars:
        ``polars.from_arrow``); the carrier-rate window apart, being of another length."""
        import pyarrow as pa

        n = self.traces["t_s"].size
        return pa.table({k: np.asarray(v) for k, v in self.traces.items() if v.size == n})


def with_fixed_point(cfg: Config) -> Config:
    """``cfg`` on the fixed-point firmware (``sim.controller = "fixed"``).

    Examples
    --------
    >>> with_fixed_point(config()).sim.controller
    'fixed'
    """
    cfg = _config("with_fixed_point", cfg)
    return with_values(cfg, {"sim.controller": "fixed"}, source="api.with_fixed_point")


def simulate(cfg: Config) -> Result:
    """Run ``cfg`` in memory (``gpcemu simulate``).

    Examples
    --------
    >>> r = simulate(config(values={"sim.controller": "fixed", "scenario.duration_s": 0.1}))
    >>> int(np.abs(r.traces["code"]).max()) <= 32767
    True
    """
    from gpcemu.core.build import n_samples
    from gpcemu.core.simulate import IN_MEMORY_MAX_SAMPLES
    from gpcemu.core.simulate import simulate as _simulate

    cfg = _config("simulate", cfg)
    if n_samples(cfg) > IN_MEMORY_MAX_SAMPLES:
        raise ConfigError(
            f"api.simulate: {n_samples(cfg)} control periods do not fit in memory as traces "
            f"(allowed: at most {IN_MEMORY_MAX_SAMPLES}; a longer run streams its traces to "
            f"disk: gpcemu simulate --out DIR, then np.load(DIR/traces/NAME.npy, mmap_mode='r'))"
        )
    run = _simulate(cfg)
    return Result(cfg, run.metrics, run.traces())


def firmware_against_reference(cfg: Config, steps: int = 2000, seed: int = 0) -> dict:
    """The configured firmware against its float64 reference, step by step from the same
    state on servo-sized, full-scale and near-zero inputs: the largest code difference
    ``observed`` beside the derived ``bound`` of it (the regression check of a tuning:
    ``observed["code"] <= bound["code"]``). ``sim.controller = "float32"`` checks the
    single-precision firmware against its bound; otherwise the Q-format firmware (the
    float64 controller has no firmware of its own to check). The bounds cover the clamp
    law: a constrained configuration (``controller.constraints = "qp"``) is refused, not
    checked on another law.

    Examples
    --------
    >>> c = firmware_against_reference(config(), steps=200)
    >>> c["observed"]["code"] <= c["bound"]["code"]
    True
    """
    from gpcemu.core.design.bound_check import observed_error, observed_f32_error
    from gpcemu.core.design.float32_bound import step_bound
    from gpcemu.core.design.pack import reference_of
    from gpcemu.core.design.quantize import error_bound
    from gpcemu.core.plan import plan, plan_fixed

    cfg = _config("firmware_against_reference", cfg)
    steps = _arg("firmware_against_reference", "steps", steps)
    seed = _arg("firmware_against_reference", "seed", seed)
    if cfg.controller.constraints != "clamp":
        raise ConfigError(
            f"api.firmware_against_reference: controller.constraints = "
            f"'{cfg.controller.constraints}' has no per-step bound to check against "
            f"(allowed: 'clamp'; the constrained step's C is checked bit for bit by gpcemu sil)"
        )
    if cfg.sim.controller == "float32":
        p = plan(cfg)
        return {
            "firmware": "float32",
            "observed": observed_f32_error(reference_of(p.design, p.firmware), steps, seed),
            "bound": step_bound(p.design, p.firmware),
        }
    p = plan_fixed(cfg)
    qz = p.q_format()[0]
    return {
        "firmware": "fixed",
        "observed": observed_error(reference_of(p.design, p.firmware), qz, steps, seed),
        "bound": error_bound(qz, p.design, p.firmware),
        "formats": {"rate_q": qz.qy, "row_q": qz.qe, "code_q": qz.qu},
    }


def codegen(cfg: Config, out: str) -> dict:
    """Write the C bundle for the DSP into the folder ``out`` (``gpcemu codegen``).

    Parameters
    ----------
    cfg : Config
        The tuning to generate.
    out : str
        The bundle's folder: new, empty, or one gpcemu wrote (:mod:`gpcemu.output.folders`:
        whole or not at all).

    Returns
    -------
    dict
        ``folder``, ``files`` and the number of test ``vectors``.

    Examples
    --------
    >>> import os, tempfile
    >>> info = codegen(config(), os.path.join(tempfile.mkdtemp(), "c"))
    >>> "gpc_ctrl.c" in info["files"] and info["vectors"] > 1000
    True
    """
    from gpcemu.handoff.bundle import write_bundle

    return write_bundle(_config("codegen", cfg), _path("codegen", "out", out))


def hdl(cfg: Config, out: str, periods: int = 10_000, seed: int = 1) -> dict:
    """Write the Verilog bundle of the PWM block into ``out`` (``gpcemu hdl``): the
    module, its co-simulation (``periods`` carrier periods of random writes, ``seed``) and
    the self-checking testbench's vectors.

    Examples
    --------
    >>> import os, tempfile
    >>> info = hdl(config(), os.path.join(tempfile.mkdtemp(), "hdl"), periods=100)
    >>> "tb_vectors.v" in info["files"] and "stimulus.txt" in info["files"]
    True
    """
    from gpcemu.fpga.bundle import write_bundle

    cfg = _config("hdl", cfg)
    periods, seed = _arg("hdl", "periods", periods), _arg("hdl", "seed", seed)
    return write_bundle(cfg, _path("hdl", "out", out), periods, seed)


def sweep(cfg: Config, grid: dict[str, list], out: str, seeds: int = 0, workers: int | None = 0):
    """Run the product of the ``grid`` axes (``{"plant.inertia_factor": [0.5, 1, 2]}``)
    into ``out`` (``gpcemu sweep``) and return its table.

    Parameters
    ----------
    cfg : Config
        The base configuration every run starts from.
    grid : dict
        Each key's values; the runs are their product.
    out : str
        The campaign's folder (``results.parquet``, ``summary.md``, plots).
    seeds : int
        Gyro-noise seeds per point (0: the base's seed).
    workers : int or None
        0: in this process; ``None``: a local cluster, one worker a core.

    Returns
    -------
    pyarrow.Table
        One row per run: the swept values, every metric, ``status``.

    Examples
    --------
    >>> import os, tempfile
    >>> base = config(values={"scenario.duration_s": 0.05})
    >>> t = sweep(base, {"controller.p": [4, 6]}, os.path.join(tempfile.mkdtemp(), "s"))
    >>> t.column("controller.p").to_pylist(), t.column("status").to_pylist()
    ([4, 6], ['ok', 'ok'])
    """
    from gpcemu.campaigns.axes import SweepSpec, grid_axis
    from gpcemu.campaigns.cluster import check_workers
    from gpcemu.campaigns.sweep import run_sweep
    from gpcemu.campaigns.table import read_table

    cfg = _config("sweep", cfg)
    out = _path("sweep", "out", out)
    seeds, workers = _arg("sweep", "seeds", seeds), _arg("sweep", "workers", workers)
    check_workers(workers)
    if not isinstance(grid, dict) or not grid:
        raise ConfigError(f"api.sweep: grid = {grid!r} (allowed: a non-empty dict of axes)")
    axes = []
    for key, values in grid.items():
        if isinstance(values, np.ndarray) and values.ndim == 1:
            values = values.tolist()
        if not isinstance(key, str) or not isinstance(values, (list, tuple)) or not values:
            raise ConfigError(f"sweep axis '{key}' (allowed: a non-empty list of values)")
        axes.append(grid_axis(f"{key}=" + ",".join(str(v) for v in values), "sweep axis"))
    spec = SweepSpec(grid=axes, seeds=seeds, base_seed=cfg.gyro.seed)
    run_sweep(cfg, spec, out, workers=workers, progress=False)
    return read_table(f"{out}/results.parquet")
