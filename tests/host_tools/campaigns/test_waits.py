"""Bounded waits: ``--scheduler`` gives up within its 3 s whatever listens at the address
(nothing, a server that accepts and never answers, an HTTP server, one that sends junk),
in one line and exit 1, with nothing written. The servers are real sockets on 127.0.0.1,
started and stopped here."""

from __future__ import annotations

import contextlib
import socket
import threading
import time

import distributed  # noqa: F401 (imported before the clock starts: the wait is timed)
import pytest

from gpcemu.campaigns.cluster import CONNECT_S
from gpcemu_testing import run_cli

pytestmark = pytest.mark.processes


def _serve(behaviour: str, stop: threading.Event) -> int:
    srv = socket.socket()
    srv.bind(("127.0.0.1", 0))
    srv.listen()
    srv.settimeout(0.1)
    held = []

    def loop():
        while not stop.is_set():
            try:
                c, _ = srv.accept()
            except TimeoutError:
                continue
            held.append(c)
            if behaviour == "junk":
                c.sendall(b"\xff" * 64 + b"not dask\n")
            elif behaviour == "http":  # answers only what it is asked, as HTTP does
                c.settimeout(5)
                with contextlib.suppress(OSError):
                    c.recv(1024)
                    c.sendall(b"HTTP/1.0 400 Bad Request\r\nContent-Length: 0\r\n\r\n")
                c.close()  # then hangs up, as an HTTP/1.0 server does
        for c in held:
            c.close()
        srv.close()

    threading.Thread(target=loop, daemon=True).start()
    return srv.getsockname()[1]


@pytest.mark.parametrize("behaviour", ["silent", "junk", "http"])
def test_a_scheduler_address_that_is_no_scheduler_fails_within_its_timeout(tmp_path, behaviour):
    stop = threading.Event()
    port = _serve(behaviour, stop)
    try:
        t0 = time.perf_counter()
        where = ["--scheduler", f"tcp://127.0.0.1:{port}", "--out", str(tmp_path / "o")]
        r = run_cli("sweep", "--grid", "controller.p=4,5", "--duration", "0.05", *where)
        took = time.perf_counter() - t0
    finally:
        stop.set()
    assert r.returncode == 1 and "cannot connect" in r.stderr, r.stderr
    assert len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert took < CONNECT_S + 1.5, took
    assert not (tmp_path / "o").exists()
