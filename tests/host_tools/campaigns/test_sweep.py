"""``gpcemu sweep`` on real Dask: a LocalCluster, a real scheduler and workers, a killed
worker, an interrupted and resumed sweep, bad axes, failing rows."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from gpcemu.campaigns.axes import SweepSpec, grid_axis
from gpcemu.campaigns.sweep import journal_path, run_sweep
from gpcemu.campaigns.table import read_table
from gpcemu.core.config import resolve
from gpcemu_testing import ROOT, run_cli
from gpcemu_testing.cases import rows_of, same
from gpcemu_testing.dask_procs import DaskProcesses

pytestmark = [pytest.mark.slow, pytest.mark.processes]
HARDWARE = str(ROOT / "configs" / "hardware.toml")


def done_when_spec() -> SweepSpec:
    return SweepSpec(
        grid=[
            grid_axis("plant.inertia_factor=0.5,1,2,4"),
            grid_axis("controller.alpha=0.6,0.73,0.85"),
        ],
        seeds=2,
    )


def test_local_cluster_table_equals_serial_and_simulate(tmp_path):
    base = resolve(config_file=HARDWARE)
    serial = run_sweep(base, done_when_spec(), str(tmp_path / "serial"), workers=0, progress=False)
    par = run_sweep(
        base, done_when_spec(), str(tmp_path / "par"), workers=2, batch=2, progress=False
    )
    assert serial["runs"] == par["runs"] == 24 and par["timing"]["workers"] == 2
    a, b = rows_of(tmp_path / "serial"), rows_of(tmp_path / "par")
    assert [r["run_index"] for r in b] == list(range(24))
    assert same(a, b)
    workers = set(
        read_table(str(tmp_path / "par" / "results.parquet")).column("worker").to_pylist()
    )
    assert len(workers) >= 2  # the rows really ran on the cluster (and the first in process)
    assert not os.path.exists(journal_path(str(tmp_path / "par")))
    for f in ("summary.md", "heatmaps.png", "metrics_vs_axes.png", "base.toml", "sweep.json"):
        assert (tmp_path / "par" / f).stat().st_size > 0
    # a row is what `gpcemu simulate` gives for the same configuration
    r = b[13]
    res = run_cli(
        "simulate",
        "--config",
        HARDWARE,
        "--set",
        f"plant.inertia_factor={r['plant.inertia_factor']!r}",
        "--set",
        f"controller.alpha={r['controller.alpha']!r}",
        "--set",
        f"gyro.seed={r['gyro.seed']}",
        "--json",
    )
    assert res.returncode == 0, res.stderr
    m = json.loads(res.stdout)["metrics"]
    assert all(m[k] == r[k] for k in m if k in r), {k: (m[k], r[k]) for k in m if k in r}


def test_real_scheduler_and_workers_one_killed_mid_sweep(tmp_path):
    procs = DaskProcesses(tmp_path)
    try:
        addr = procs.scheduler()
        w1 = procs.worker(addr, "w1")
        procs.worker(addr, "w2")
        from distributed import Client

        with Client(addr, timeout="30s") as c:
            c.wait_for_workers(2, timeout=60)
        base = resolve(config_file=HARDWARE, flags={"scenario.duration_s": 20.0})
        spec = SweepSpec(grid=[grid_axis("plant.inertia_factor=0.5:2.0:40")])
        out = str(tmp_path / "sweep")
        result: dict = {}

        def go():
            result["info"] = run_sweep(base, spec, out, scheduler=addr, batch=1, progress=False)

        t = threading.Thread(target=go)
        t.start()
        jp = journal_path(out)
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and t.is_alive():
            if os.path.exists(jp) and len(Path(jp).read_text().splitlines()) >= 6:
                break
            time.sleep(0.005)
        done_at_kill = len(Path(jp).read_text().splitlines()) - 1 if os.path.exists(jp) else 0
        alive_at_kill = t.is_alive()
        procs.kill(w1)  # mid-sweep: rows are in, rows are left
        assert alive_at_kill and 5 <= done_at_kill < 40
        t.join(timeout=300)
        assert not t.is_alive() and "info" in result
        rows = rows_of(out)
        assert [r["run_index"] for r in rows] == list(range(40))  # every row, once
        assert all(r["status"] == "ok" for r in rows)
        serial = str(tmp_path / "serial")
        run_sweep(base, spec, serial, workers=0, progress=False)
        assert same(rows, rows_of(serial))  # value for value, whatever ran where
        names = set(read_table(os.path.join(out, "results.parquet")).column("worker").to_pylist())
        assert len(names) >= 2
    finally:
        procs.stop_all()


def _journal_rows(path: str) -> int:
    return max(len(Path(path).read_text().splitlines()) - 1, 0) if os.path.exists(path) else 0


def test_killed_sweep_resumes_to_the_same_table(tmp_path):
    args = [
        "sweep",
        "--config",
        HARDWARE,
        "--duration",
        "10",
        "--grid",
        "plant.inertia_factor=0.5:2:16",
        "--workers",
        "0",
        "--no-progress",
    ]
    out = str(tmp_path / "sweep")
    exe = str(Path(sys.executable).parent / "gpcemu")
    p = subprocess.Popen([exe, *args, "--out", out], start_new_session=True)
    jp = journal_path(out)
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and p.poll() is None and _journal_rows(jp) < 3:
            time.sleep(0.005)
        os.killpg(p.pid, signal.SIGKILL)  # a killed process: no chance to clean up
    finally:
        p.wait(timeout=30)
    kept = _journal_rows(jp)
    assert 3 <= kept < 16 and not os.path.exists(out)
    again = run_cli(*args, "--out", out)
    assert again.returncode == 2 and "--resume" in again.stderr
    assert again.stderr.count("\n") == 1
    res = run_cli(*args, "--out", out, "--resume", "--json")
    assert res.returncode == 0, res.stderr
    assert json.loads(res.stdout)["timing"]["resumed_rows"] >= kept - 1  # a torn last line
    # the killed process's temporary folder is gone with the resumed run
    assert [p for p in os.listdir(tmp_path) if ".new-" in p or ".old-" in p] == []
    whole = run_cli(*args, "--out", str(tmp_path / "whole"))
    assert whole.returncode == 0, whole.stderr
    assert same(rows_of(out), rows_of(tmp_path / "whole"))


@pytest.mark.parametrize(
    "axis, words",
    [
        (
            "plant.inertia_factor=-1,1",
            "sweep run 0 (controller.alpha=0.6, plant.inertia_factor=-1): "
            "config key 'plant.inertia_factor' = -1",
        ),
        ("plant.inertia=1,2", "'plant.inertia' is not a config key"),
        ("controller.correction=none,sideways", "sideways"),
    ],
)
def test_bad_axis_one_line_exit_2_no_output(tmp_path, axis, words):
    out = tmp_path / "sweep"
    res = run_cli("sweep", "--grid", "controller.alpha=0.6,0.7", "--grid", axis, "--out", str(out))
    assert res.returncode == 2 and words in res.stderr, res.stderr
    assert res.stderr.count("\n") == 1 and res.stdout == ""
    assert list(tmp_path.iterdir()) == []  # no folder, no journal, no lock


def test_failing_row_is_recorded_and_the_others_complete(tmp_path):
    out = tmp_path / "sweep"
    res = run_cli(
        "sweep",
        "--controller",
        "fixed",
        "--grid",
        "firmware.rel_tol=1e-6,1e-10,1e-5",
        "--workers",
        "0",
        "--out",
        str(out),
        "--json",
    )
    assert res.returncode == 0, res.stderr
    assert json.loads(res.stdout)["counts"] == {"ok": 2, "saturated": 0, "failed": 1}
    rows = rows_of(out)
    assert [r["status"] for r in rows] == ["ok", "failed", "ok"]
    assert "rel_tol" in rows[1]["message"] and rows[1]["itse"] is None
    assert rows[0]["itse"] > 0 and "failed" in (out / "summary.md").read_text()


def test_a_tls_cluster_of_ones_own_as_the_readme_sets_it_up(tmp_path):
    """The README's recipe: a self-signed certificate (openssl), a ``dask scheduler`` and
    ``dask worker`` that speak TLS with it, and ``gpcemu sweep --scheduler tls://...``
    with the credentials in Dask's configuration (environment variables)."""
    if shutil.which("openssl") is None:
        pytest.skip("needs openssl")
    key, cert = tmp_path / "key.pem", tmp_path / "cert.pem"
    subprocess.run(
        ["openssl", "req", "-x509", "-newkey", "rsa:2048", "-nodes", "-days", "30"]
        + ["-subj", "/CN=gpcemu", "-keyout", str(key), "-out", str(cert)],
        check=True,
        capture_output=True,
    )
    tls = ["--tls-ca-file", str(cert), "--tls-cert", str(cert), "--tls-key", str(key)]
    procs = DaskProcesses(tmp_path, tls)
    try:
        addr = procs.scheduler()
        procs.worker(addr, "w1")
        env = {
            **os.environ,
            "DASK_DISTRIBUTED__COMM__TLS__CA_FILE": str(cert),
            "DASK_DISTRIBUTED__COMM__TLS__CLIENT__CERT": str(cert),
            "DASK_DISTRIBUTED__COMM__TLS__CLIENT__KEY": str(key),
        }
        exe = str(Path(sys.executable).parent / "gpcemu")
        args = ["sweep", "--grid", "controller.p=4,5", "--duration", "0.1", "--no-progress"]
        r = subprocess.run(
            [exe, *args, "--scheduler", addr, "--json", "--out", str(tmp_path / "s")],
            env=env,
            capture_output=True,
            text=True,
            timeout=300,
        )
        assert r.returncode == 0, r.stderr
        assert json.loads(r.stdout)["counts"]["ok"] == 2
        without = subprocess.run(  # the same cluster without the credentials: one line
            [exe, *args, "--scheduler", addr, "--out", str(tmp_path / "t")],
            capture_output=True,
            text=True,
            timeout=300,
        )
        assert without.returncode == 2 and "needs TLS credentials" in without.stderr
        assert len(without.stderr.strip().splitlines()) == 1
    finally:
        procs.stop_all()
