"""One row of a campaign: a run of the base configuration with the row's values set, as
``gpcemu simulate --set KEY=VALUE ...`` would run it, and its metrics or why it failed.

A row's ``status`` is ``ok``; ``saturated`` when the run completed but the firmware's code
saturated or its 32-bit accumulator overflowed (an unstable or overdriven loop; the
metrics are kept); or ``failed`` when the run raised (a design that does not quantise, for
one, or a metric that came out non-finite: null, and named), with the message. A failed
row never stops a campaign.

>>> from gpcemu.core.config import resolve
>>> from gpcemu.campaigns.axes import RunSpec
>>> row = run_row(resolve(), RunSpec(0, 0, 0, {"controller.alpha": 0.6}, None))
>>> row["status"], row["controller.alpha"], row["overshoot_pct"] < 10
('ok', 0.6, True)
"""

from __future__ import annotations

import math
import os
import socket
import time

from gpcemu.campaigns.axes import RunSpec
from gpcemu.core.config import Config, with_values
from gpcemu.core.metrics import METRIC_NAMES
from gpcemu.core.simulate import simulate

STATUSES = ("ok", "saturated", "failed")
COUNT_METRICS = ("saturations", "overflows", "missed_writes")
"""Integer metrics (counts); every name of METRIC_NAMES is a float or null."""
ROW_METRICS = METRIC_NAMES + COUNT_METRICS
MACHINE_COLUMNS = ("wall_s", "worker")
"""Columns that say where and how fast a row ran, not what it gave: the only ones that may
differ between two runs of one campaign."""


def config_of(base: Config, run: RunSpec) -> Config:
    """The configuration of ``run``: ``base`` with the run's values and seed."""
    values = dict(run.values)
    if run.seed is not None:
        values["gyro.seed"] = run.seed
    return with_values(base, values, source="the sweep")


def worker_name() -> str:
    """This process's Dask worker address, or ``host:pid`` outside a worker."""
    try:
        from distributed import get_worker

        return str(get_worker().address)
    except (ImportError, ValueError):
        return f"{socket.gethostname()}:{os.getpid()}"


def _status(m: dict) -> tuple[str, str]:
    notes = []
    if m.get("saturations"):
        notes.append(f"code saturated in {m['saturations']} step(s)")
    if m.get("overflows"):
        notes.append(f"{m['overflows']} 32-bit overflow(s)")
    return ("saturated" if notes else "ok"), "; ".join(notes)


def run_row(base: Config, run: RunSpec, worker: str | None = None) -> dict:
    """Run one row; never raises for a run that fails (its row says why). ``worker``:
    where it runs (default: asked of this process)."""
    t0 = time.perf_counter()
    row: dict = {"run_index": run.index, "point": run.point, "repeat": run.repeat}
    row.update(run.values)
    metrics: dict = {}
    try:
        cfg = config_of(base, run)
        row["gyro.seed"] = cfg.gyro.seed
        metrics = simulate(cfg).metrics
        status, message = _status(metrics)
    except Exception as exc:  # the row records it; the campaign goes on
        row.setdefault("gyro.seed", base.gyro.seed if run.seed is None else run.seed)
        status = "failed"
        message = f"{type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else ''}"
    for k in ROW_METRICS:
        row[k] = metrics.get(k)
    bad = [k for k in ROW_METRICS if isinstance(row[k], float) and not math.isfinite(row[k])]
    if bad:  # never a row of the table: null, and the row failed saying which
        row.update(dict.fromkeys(bad))
        status, message = "failed", f"not finite: {', '.join(bad)}"
    row.update(status=status, message=message)
    row["wall_s"] = time.perf_counter() - t0
    row["worker"] = worker or worker_name()
    return row


def run_batch(base: Config, runs: list[RunSpec]) -> list[dict]:
    """The rows of ``runs``, in order: the unit of work a campaign hands a worker."""
    limit_blas_threads()
    where = worker_name()
    return [run_row(base, r, where) for r in runs]


_BLAS_LIMITED = False


def limit_blas_threads() -> None:
    """One BLAS thread in this process: the design's algebra is small, and a worker per
    core with several BLAS threads each oversubscribes the machine."""
    global _BLAS_LIMITED
    if not _BLAS_LIMITED:
        from threadpoolctl import threadpool_limits

        threadpool_limits(1, user_api="blas")
        _BLAS_LIMITED = True
