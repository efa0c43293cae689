"""Where a campaign's runs execute: Dask (``dask.distributed``).

By default an embedded ``LocalCluster`` on 127.0.0.1 with one single-threaded worker
process per core, started and shut down by the command; with a scheduler address, an
existing cluster (``dask scheduler`` / ``dask worker``). With ``workers=0`` the runs
execute in this process, one after the other (the reference a cluster is checked against).

Runs are batched into tasks so that Dask's dispatch (about a millisecond per task) stays
small next to the runs; a batch's rows come back together. A worker that dies has its
tasks re-run elsewhere by the scheduler; the caller keeps each row once (by run index).
"""

from __future__ import annotations

import contextlib
import logging
import os
import sys
import time
from collections.abc import Callable, Iterator
from typing import Any

from host_tools.config import ConfigError
from host_tools.errors import ToolError

WORKER_ENV = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
"""The environment a local worker process starts with: one BLAS thread (a worker per
core), and, unlike Dask's default, glibc's own malloc trimming: Dask sets
MALLOC_TRIM_THRESHOLD_=65536 to hand memory back to the system sooner, which made every
run 15 % slower here (3.9 ms against 3.4 ms for a 1 s run: its arrays are freed and
faulted in again)."""


CONNECT_TIMEOUT = "3s"
"""How long ``--scheduler`` is tried before the command gives up (one line, exit 1)."""


class Serial:
    """Runs in this process: what :func:`execute` is handed instead of a Dask client."""


def check_address(scheduler: str | None) -> None:
    """Refuse a scheduler address that is not ``tcp://HOST:PORT`` (or tls://)."""
    if scheduler is None:
        return
    proto, _, rest = scheduler.partition("://")
    host, _, port = rest.rpartition(":")
    if proto not in ("tcp", "tls") or not host or not port.isdigit():
        raise ConfigError(f"--scheduler '{scheduler}' (allowed: tcp://HOST:PORT)")


@contextlib.contextmanager
def open_executor(workers: int | None, scheduler: str | None) -> Iterator[Any]:
    """A Dask client (or :class:`Serial` for ``workers == 0``), closed on exit, with the
    cluster it started if it started one."""
    if workers == 0 and scheduler is None:
        yield Serial()
        return
    import dask.config
    from distributed import Client, LocalCluster

    if scheduler is not None:
        check_address(scheduler)
        try:
            client = Client(scheduler, timeout=CONNECT_TIMEOUT)
        except (OSError, TimeoutError) as exc:
            raise ToolError(f"--scheduler '{scheduler}': cannot connect ({exc})") from None
        with client:
            client.wait_for_workers(1, timeout=60)
            yield client
        return
    n = workers or os.cpu_count() or 1
    with dask.config.set({"distributed.nanny.pre-spawn-environ": WORKER_ENV}):
        cluster = LocalCluster(
            n_workers=n,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            dashboard_address=None,  # pyright: ignore[reportArgumentType] (None: no dashboard)
            silence_logs=logging.ERROR,
        )
    try:
        with Client(cluster) as client:
            yield client
    finally:
        cluster.close()


def n_workers(client) -> int:
    """The workers the client can use (1 for :class:`Serial`)."""
    if isinstance(client, Serial):
        return 1
    return max(len(client.scheduler_info(n_workers=-1)["workers"]), 1)


def batch_size(n_runs: int, workers: int, run_s: float, target_s: float = 0.5) -> int:
    """Runs per task: about ``target_s`` of work, and at least four tasks per worker so
    that the last ones balance."""
    by_time = max(1, int(target_s / max(run_s, 1e-6)))
    by_balance = max(1, -(-n_runs // (4 * workers)))
    return min(by_time, by_balance)


def execute(
    client,
    fn: Callable,
    shared: Any,
    batches: list[list],
    on_rows: Callable[[list], object],
    name: str,
) -> None:
    """Run ``fn(shared, batch)`` for every batch and hand each result to ``on_rows`` as it
    arrives (in completion order)."""
    if isinstance(client, Serial):
        for b in batches:
            on_rows(fn(shared, b))
        return
    from distributed import as_completed

    shared_f = client.scatter(shared, broadcast=True, hash=False)
    futures = [
        client.submit(fn, shared_f, b, key=f"{name}-{i}", pure=False, retries=2)
        for i, b in enumerate(batches)
    ]
    try:
        for _fut, rows in as_completed(futures, with_results=True):
            on_rows(rows)
    finally:
        client.cancel(futures)


def progress_bar(total: int, initial: int, unit: str, command: str, enabled: bool):
    """A campaign's progress on stderr (done/total, rate, ETA), shown after a second."""
    from tqdm import tqdm

    return tqdm(
        total=total,
        initial=initial,
        unit=unit,
        desc=command,
        file=sys.stderr,
        delay=1.0,
        disable=not enabled,
        dynamic_ncols=True,
    )


def warm_workers(client, fn: Callable, *args) -> float:
    """Run ``fn(*args)`` once on every worker (loads the compiled kernels from the Numba
    cache while nothing else waits); return the wall time it took."""
    t0 = time.perf_counter()
    if not isinstance(client, Serial):
        client.run(fn, *args)
    return time.perf_counter() - t0
