"""Where a campaign's runs execute: Dask (``dask.distributed``).

By default an embedded ``LocalCluster`` on 127.0.0.1 with one single-threaded worker
process per core, started and shut down by the command; with a scheduler address, an
existing cluster (``dask scheduler`` / ``dask worker``). With ``workers=0`` the runs
execute in this process, one after the other (the reference a cluster is checked against).

Only its owner gets in: the embedded cluster speaks TLS with credentials made for the run
(Dask's ``Security.temporary()``: a CA and a certificate held in this process's memory and
handed to the workers it starts), so another user or process of the machine cannot
connect to its scheduler and run code as the sweep's user. ``tls://HOST:PORT`` reaches a
cluster of one's own with the credentials of Dask's configuration
(``distributed.comm.tls.*``). No dashboard unless asked for, then on a free port, named in
the command's output. The local workers are bounded by the machine: at most one per core,
and no more than the available memory holds at :data:`WORKER_MIB` each.

Runs are batched into tasks so that Dask's dispatch (about a millisecond per task) stays
small next to the runs; a batch's rows come back together. A worker that dies has its
tasks re-run elsewhere by the scheduler; the caller keeps each row once (by run index).
"""

from __future__ import annotations

import contextlib
import logging
import os
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterator
from typing import Any

from gpcemu.output.errors import ConfigError, ToolError
from gpcemu.output.signals import check_signals

WORKER_ENV = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
"""The environment a local worker process starts with: one BLAS thread (a worker per
core), and, unlike Dask's default, glibc's own malloc trimming: Dask sets
MALLOC_TRIM_THRESHOLD_=65536 to hand memory back to the system sooner, which made every
run 15 % slower here (3.9 ms against 3.4 ms for a 1 s run: its arrays are freed and
faulted in again)."""


WORKER_MIB = 520
"""A local worker's footprint: the resident size of the worker process after a warm run
and of its nanny, together (:func:`footprint_mib`; ``gpcemu bench`` prints it: 520 MiB
on the paper's configuration here)."""
CONNECT_S = 3.0
"""How long ``--scheduler`` is tried, connection and Dask's handshake together, before the
command gives up (one line, exit 1): whatever listens there (an HTTP server, a server
that accepts and never answers, one that sends junk)."""
WORKERS_WAIT_S = 60.0
"""How long a cluster of one's own may take to show its first worker."""


class Serial:
    """Runs in this process: what :func:`execute` is handed instead of a Dask client."""


def check_address(scheduler: str | None) -> None:
    """Refuse a scheduler address that is not ``tcp://HOST:PORT`` (or tls://)."""
    if scheduler is None:
        return
    proto, _, rest = scheduler.partition("://")
    host, _, port = rest.rpartition(":")
    if proto not in ("tcp", "tls") or not host or not port.isdigit():
        raise ConfigError(
            f"--scheduler '{scheduler}' (allowed: tcp://HOST:PORT or tls://HOST:PORT)"
        )


def cores() -> int:
    """The cores this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        return os.cpu_count() or 1


def available_mib() -> float:
    """The memory available for new processes (MemAvailable), in MiB."""
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) / 1024
    except OSError:
        pass
    return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_AVPHYS_PAGES") / 2**20


def footprint_mib() -> float:
    """Run on a local worker: its resident size and its nanny's (the parent), in MiB."""
    import psutil  # a dependency of distributed

    me = psutil.Process()
    parent = me.parent()
    rss = me.memory_info().rss + (parent.memory_info().rss if parent is not None else 0)
    return rss / 2**20


def check_workers(workers: int | None) -> None:
    """Refuse more local workers than the cores, or than the available memory holds."""
    if not workers:
        return
    by_mem = max(1, int(available_mib() // WORKER_MIB))
    most = min(cores(), by_mem)
    if workers > most:
        raise ConfigError(
            f"--workers {workers} (allowed: 0 to {most} here: {cores()} cores, and memory "
            f"for {by_mem} workers of {WORKER_MIB} MiB)"
        )


HTTP_OFF = {"distributed.scheduler.http.routes": [], "distributed.worker.http.routes": []}
"""Dask's HTTP routes (dashboard, metrics, JSON state) off: nothing served over HTTP."""


def has_dashboard() -> bool:
    """Whether Dask can serve its dashboard here (it needs bokeh)."""
    import importlib.util

    return importlib.util.find_spec("bokeh") is not None


@contextlib.contextmanager
def open_executor(
    workers: int | None, scheduler: str | None, tls: bool = True, dashboard: bool = False
) -> Iterator[Any]:
    """A Dask client (or :class:`Serial` for ``workers == 0``), closed on exit, with the
    cluster it started if it started one; ``tls``: the embedded cluster's credentials
    (off only to measure what they cost); ``dashboard``: serve one on a free port
    (``client.dashboard_link``)."""
    check_workers(workers)
    if workers == 0 and scheduler is None:
        yield Serial()
        return
    import dask.config
    from distributed import Client, LocalCluster

    if scheduler is not None:
        check_address(scheduler)
        if scheduler.startswith("tls://"):
            from distributed.security import Security

            sec = Security()
            if not (sec.tls_ca_file and sec.tls_client_cert):
                raise ConfigError(
                    f"--scheduler '{scheduler}' needs TLS credentials (allowed: Dask's "
                    "distributed.comm.tls.ca-file, .client.cert and .client.key, e.g. "
                    "DASK_DISTRIBUTED__COMM__TLS__CA_FILE=ca.pem)"
                )
        client = _connect(Client, scheduler)
        with client:
            try:
                client.wait_for_workers(1, timeout=WORKERS_WAIT_S)
            except (OSError, TimeoutError):
                raise ToolError(
                    f"--scheduler '{scheduler}': no worker joined within {WORKERS_WAIT_S:g} s"
                ) from None
            yield client
        return
    n = workers or cores()
    quiet = {} if dashboard else HTTP_OFF
    # multiprocessing starts its resource tracker from the first thread that makes a lock
    # (Dask's event loop) and then unblocks SIGINT and SIGTERM in that thread (it does not
    # restore the mask), so the workers it then starts would run unblocked: started here,
    # before the signals are held, it leaves the event loop's mask alone
    from multiprocessing import resource_tracker

    resource_tracker.ensure_running()
    with (
        dask.config.set({"distributed.nanny.pre-spawn-environ": WORKER_ENV, **quiet}),
        _signals_held(),
    ):
        cluster = LocalCluster(
            n_workers=n,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            security=True if tls else None,
            # Dask's scheduler always listens for HTTP (on 8787 unless told): on a free
            # loopback port, and with no routes unless the dashboard is asked for
            dashboard_address="127.0.0.1:0",
            scheduler_kwargs={"dashboard": dashboard},
            # the workers report a stop they did not expect (Ctrl-C, a lost scheduler) at
            # ERROR: silent, as a campaign's failures are its rows' and the command's own
            silence_logs=logging.CRITICAL,
        )
    try:
        with Client(cluster) as client:
            yield client
    except BaseException as exc:  # the stop is silent, as the start was
        if not isinstance(exc, Exception):  # Ctrl-C, SIGTERM: the command is ending
            _logs_off()
        with _signals_held():
            cluster.close()
        stop_children()
        raise
    with _signals_held():  # the stop itself is not cut short by a Ctrl-C
        cluster.close()
    stop_children()


def _logs_off() -> None:
    """Dask's loggers, and those of the event loop under it, silent from now on: a cluster
    stopped by a signal reports its closed connections (at CRITICAL, even, and from its
    event loop after the stop returns), which is no news to whoever pressed Ctrl-C. The
    command is ending: they stay off."""
    prefixes = ("distributed", "tornado", "asyncio")
    names = [n for n in logging.root.manager.loggerDict if n.split(".")[0] in prefixes]
    for n in {*names, *prefixes}:
        logging.getLogger(n).setLevel(logging.CRITICAL + 1)


GROUP_SIGNALS = (signal.SIGINT, signal.SIGTERM)


@contextlib.contextmanager
def _signals_held():
    """SIGINT and SIGTERM held back in this thread, and so in every thread and worker
    process started meanwhile (a blocked mask is inherited across fork and exec): a
    Ctrl-C to the process group then reaches gpcemu alone, which stops its workers; they
    never print a traceback of their own. A signal held back is delivered on exit."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    old = signal.pthread_sigmask(signal.SIG_BLOCK, GROUP_SIGNALS)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


def stop_children(grace_s: float = 5.0) -> None:
    """Kill the worker processes still alive (an interrupted start, a close that timed
    out): silently, and so that the interpreter's exit does not wait for them forever."""
    import multiprocessing

    deadline = time.monotonic() + grace_s
    for p in multiprocessing.active_children():
        p.join(max(0.0, deadline - time.monotonic()))
        if p.is_alive():
            p.kill()
            p.join(1.0)


def _connect(client_type, scheduler: str):
    """A client of ``scheduler``, or one line within :data:`CONNECT_S`: Dask's own
    timeout covers the connection but not a handshake that never comes, so the attempt
    runs beside the command, which waits for it that long and no longer (a hung attempt
    is a daemon thread: it never holds the process)."""
    box: dict = {}

    def attempt():
        try:
            box["client"] = client_type(scheduler, timeout=f"{CONNECT_S}s")
        except BaseException as exc:  # handed to the command below
            box["error"] = exc

    t = threading.Thread(target=attempt, name="gpcemu-connect", daemon=True)
    t.start()
    t.join(CONNECT_S)
    if "client" in box:
        return box["client"]
    if t.is_alive():
        why = f"no Dask scheduler answered within {CONNECT_S:g} s"
    else:
        exc = box.get("error")
        first = str(exc).splitlines()[0] if exc is not None and str(exc) else ""
        why = f"{type(exc).__name__}: {first}" if exc is not None else "no client"
    raise ToolError(
        f"--scheduler '{scheduler}': cannot connect ({why}; allowed: the address of a "
        f"running Dask scheduler)"
    )


def announce_dashboard(client, asked: bool) -> str | None:
    """The dashboard's address when it was asked for, said once on stderr; else None."""
    if not asked or isinstance(client, Serial):
        return None
    link = str(client.dashboard_link)
    print(f"gpcemu: the Dask dashboard is at {link}", file=sys.stderr)
    return link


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
            check_signals()  # a signal noted and swallowed: the campaign ends between rows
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
            check_signals()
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
