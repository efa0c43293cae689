"""Only its owner gets in, and the machine bounds the workers: the embedded cluster speaks
TLS with credentials made for the run (a client with other credentials, or none, is
refused while it runs), serves nothing over HTTP unless the dashboard is asked for, and
``--workers`` beyond the cores or the memory is one line, exit 2, before any process
starts. Real LocalClusters on 127.0.0.1, stopped by the context that starts them."""

from __future__ import annotations

import signal
import socket
import subprocess
import sys
import time
import urllib.error
import urllib.request
from pathlib import Path

import pytest

from gpcemu.campaigns import cluster
from gpcemu_testing import run_cli

pytestmark = pytest.mark.processes


def _listening(port: int) -> bool:
    with socket.socket() as s:
        s.settimeout(1.0)
        return s.connect_ex(("127.0.0.1", port)) == 0


def _holds_sigint(status: str) -> bool:
    """Whether a process's ``/proc/PID/status`` says it blocks SIGINT (the thread that
    reads it: a worker's main thread)."""
    (blk,) = (line.split()[1] for line in status.splitlines() if line.startswith("SigBlk:"))
    return bool(int(blk, 16) >> (signal.SIGINT - 1) & 1)


@pytest.mark.slow
def test_the_embedded_cluster_lets_in_its_owner_only():
    from distributed import Client
    from distributed.security import Security

    before = signal.getsignal(signal.SIGINT)
    with cluster.open_executor(2, None) as client:
        # a Ctrl-C to the process group is gpcemu's alone: every worker holds SIGINT
        # back from its start (multiprocessing's resource tracker, started from Dask's
        # event loop, unblocked the signals there: a worker then started with Python's
        # handler printed a KeyboardInterrupt traceback while still importing); the owner
        # has its handler and its mask back
        held = client.run(lambda: _holds_sigint(Path("/proc/self/status").read_text()))
        assert list(held.values()) == [True, True], held
        assert signal.getsignal(signal.SIGINT) is before
        assert signal.SIGINT not in signal.pthread_sigmask(signal.SIG_BLOCK, [])
        addr = client.scheduler.address
        assert addr.startswith("tls://127.0.0.1:"), addr
        assert client.submit(lambda: 41 + 1).result() == 42  # the owner's own client
        with pytest.raises(Exception, match=r"(?i)certificate|tls|ssl"):  # other credentials
            Client(addr, timeout="3s", security=Security.temporary())
        plain = addr.replace("tls://", "tcp://")  # no credentials at all, in plain TCP
        code = f"from distributed import Client; Client({plain!r}, timeout='3s'); print('IN')"
        try:
            r = subprocess.run(
                [sys.executable, "-c", code], capture_output=True, text=True, timeout=30
            )
            assert r.returncode != 0 and "IN" not in r.stdout, r.stdout
        except subprocess.TimeoutExpired:
            pass  # it never got in either
        # Dask's HTTP server: on a free loopback port, with nothing behind it
        http = client.scheduler_info()["services"]["dashboard"]
        assert http != 8787
        for path in ("/", "/status", "/json/identity.json", "/metrics", "/health"):
            with pytest.raises(urllib.error.HTTPError) as e:
                urllib.request.urlopen(f"http://127.0.0.1:{http}{path}", timeout=5)
            assert e.value.code == 404, path


def test_workers_beyond_the_machine_are_refused_at_once(tmp_path):
    most = min(cluster.cores(), int(cluster.available_mib() // cluster.WORKER_MIB))
    t0 = time.perf_counter()
    r = run_cli(
        "sweep",
        "--grid",
        "controller.p=4,5",
        "--workers",
        str(most + 1),
        "--out",
        str(tmp_path / "s"),
    )
    assert r.returncode == 2 and f"--workers {most + 1} (allowed: 0 to {most} here" in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and time.perf_counter() - t0 < 5.0
    assert list(tmp_path.iterdir()) == []
    with pytest.raises(Exception, match="--workers 1000"):
        cluster.check_workers(1000)
    cluster.check_workers(most)


def test_the_run_count_is_bounded_before_anything_is_enumerated(tmp_path):
    t0 = time.perf_counter()
    r = run_cli(
        "sweep",
        "--grid", "controller.alpha=0.5:0.9:1000",
        "--grid", "plant.inertia_factor=0.5:4:1000",
        "--out", str(tmp_path / "s"),
    )  # fmt: skip
    assert r.returncode == 2 and "the sweep has 1000000 runs (allowed: at most 20000" in r.stderr
    assert time.perf_counter() - t0 < 5.0 and list(tmp_path.iterdir()) == []
    args = ["sweep", "--grid", "controller.p=4,5,6", "--workers", "0", "--duration", "0.05"]
    small = run_cli(*args, "--max-runs", "2", "--out", str(tmp_path / "a"))
    assert small.returncode == 2 and "has 3 runs (allowed: at most 2" in small.stderr
    assert run_cli(*args, "--max-runs", "3", "--out", str(tmp_path / "b")).returncode == 0


def test_a_dashboard_only_when_asked_for(tmp_path):
    args = ["sweep", "--grid", "controller.p=4,5", "--out", str(tmp_path / "s")]
    if not cluster.has_dashboard():
        r = run_cli(*args, "--dashboard")
        assert r.returncode == 2 and "--dashboard needs bokeh" in r.stderr
    r = run_cli(*args, "--dashboard", "--workers", "0")
    assert r.returncode == 2 and "--dashboard with --workers 0" in r.stderr
