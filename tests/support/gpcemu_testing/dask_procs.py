"""Real Dask processes for the tests: a ``dask scheduler`` and ``dask worker`` started on
127.0.0.1 at free ports, each in its own process group, and always stopped."""

from __future__ import annotations

import contextlib
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

DASK = str(Path(sys.executable).parent / "dask")
ENV = {**os.environ, "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"}


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class DaskProcesses:
    """Start with :meth:`scheduler` and :meth:`worker`; :meth:`stop_all` kills them all."""

    def __init__(self, log_dir: Path, tls: list[str] | None = None):
        """``tls``: the ``--tls-ca-file/--tls-cert/--tls-key`` options of a cluster that
        speaks TLS (None: plain TCP)."""
        self.procs: list[subprocess.Popen] = []
        self.log_dir = log_dir
        self.tls = tls or []

    def _start(self, name: str, args: list[str]) -> subprocess.Popen:
        log = open(self.log_dir / f"{name}.log", "w")  # noqa: SIM115 (the process holds it)
        p = subprocess.Popen(
            [DASK, *args], stdout=log, stderr=subprocess.STDOUT, env=ENV, start_new_session=True
        )
        self.procs.append(p)
        return p

    def scheduler(self) -> str:
        port = free_port()
        proto = ["--protocol", "tls", *self.tls] if self.tls else []
        self._start(
            "scheduler",
            ["scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard", *proto],
        )
        addr = f"{'tls' if self.tls else 'tcp'}://127.0.0.1:{port}"
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            with socket.socket() as s:
                if s.connect_ex(("127.0.0.1", port)) == 0:
                    return addr
            time.sleep(0.1)
        raise RuntimeError("dask scheduler did not start")

    def worker(self, addr: str, name: str) -> subprocess.Popen:
        return self._start(
            name,
            [
                "worker",
                addr,
                "--name",
                name,
                "--nthreads",
                "1",
                "--no-nanny",
                "--host",
                "127.0.0.1",
                "--no-dashboard",
                *self.tls,
            ],
        )

    @staticmethod
    def kill(p: subprocess.Popen) -> None:
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGKILL)
        p.wait(timeout=30)

    def stop_all(self) -> None:
        for p in self.procs:
            with contextlib.suppress(ProcessLookupError, subprocess.TimeoutExpired):
                self.kill(p)
