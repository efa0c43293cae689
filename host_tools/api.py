"""gpcemu as a library: the few calls a notebook, a script or a user's own pytest needs.

Every call takes a :class:`~host_tools.schema.Config` built by :func:`config` (a preset,
a TOML file and a dict of the same dotted keys as ``--set``), and refuses bad input the
way the command line does: a :class:`~host_tools.schema.ConfigError` whose message names
the key and what is allowed. Nothing here parses a command line.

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
host_tools.schema.ConfigError: config key 'controller.p' = 0 (allowed: an integer from 1 to 16)
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from host_tools.config import resolve, with_values
from host_tools.schema import Config, ConfigError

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
    cfg = resolve(preset, file)
    return with_values(cfg, values, source="api.config") if values else cfg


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
    return with_values(cfg, {"sim.controller": "fixed"}, source="api.with_fixed_point")


def simulate(cfg: Config) -> Result:
    """Run ``cfg`` in memory (``gpcemu simulate``).

    Examples
    --------
    >>> r = simulate(config(values={"sim.controller": "fixed", "scenario.duration_s": 0.1}))
    >>> int(np.abs(r.traces["code"]).max()) <= 32767
    True
    """
    from host_tools.simulate import simulate as _simulate

    run = _simulate(cfg)
    return Result(cfg, run.metrics, run.traces())


def firmware_against_reference(cfg: Config, steps: int = 2000, seed: int = 0) -> dict:
    """The fixed-point firmware against its float64 reference, step by step from the same
    state on servo-sized, full-scale and near-zero inputs: the largest code difference
    ``observed`` beside the quantiser's ``bound`` of it (the regression check of a
    tuning: ``observed["code"] <= bound["code"]``).

    Examples
    --------
    >>> c = firmware_against_reference(config(), steps=200)
    >>> c["observed"]["code"] <= c["bound"]["code"]
    True
    """
    from host_tools.design.bound_check import observed_error
    from host_tools.design.quantize import error_bound, quantize

    qz = quantize(cfg)
    return {
        "observed": observed_error(cfg, qz, steps, seed),
        "bound": error_bound(qz, cfg),
        "formats": {"rate_q": qz.qy, "row_q": qz.qe, "code_q": qz.qu},
    }


def codegen(cfg: Config, out: str) -> dict:
    """Write the C bundle for the DSP into the folder ``out`` (``gpcemu codegen``).

    Parameters
    ----------
    cfg : Config
        The tuning to generate.
    out : str
        The bundle's folder: new, empty, or one gpcemu wrote (:mod:`host_tools.outputs`:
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
    from host_tools.handoff.bundle import write_bundle

    return write_bundle(cfg, out)


def hdl(cfg: Config, out: str, periods: int = 10_000, seed: int = 1) -> dict:
    """Write the Verilog bundle of the PWM block into ``out`` (``gpcemu hdl``): the
    module, its co-simulation (``periods`` carrier periods of random writes, ``seed``) and
    the self-checking testbench's vectors.

    Examples
    --------
    >>> import os, tempfile
    >>> info = hdl(config(), os.path.join(tempfile.mkdtemp(), "hdl"), periods=20)
    >>> "tb_vectors.v" in info["files"] and "stimulus.txt" in info["files"]
    True
    """
    from host_tools.fpga.bundle import write_bundle

    return write_bundle(cfg, out, periods, seed)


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
    from host_tools.campaigns.axes import SweepSpec, grid_axis
    from host_tools.campaigns.sweep import run_sweep
    from host_tools.campaigns.table import read_table

    axes = []
    for key, values in grid.items():
        if not isinstance(values, (list, tuple)) or not values:
            raise ConfigError(f"sweep axis '{key}' (allowed: a non-empty list of values)")
        axes.append(grid_axis(f"{key}=" + ",".join(str(v) for v in values), "sweep axis"))
    spec = SweepSpec(grid=axes, seeds=seeds, base_seed=cfg.gyro.seed)
    run_sweep(cfg, spec, out, workers=workers, progress=False)
    return read_table(f"{out}/results.parquet")
