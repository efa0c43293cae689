"""Campaign throughput: how many 1 s runs a minute a sweep gets through on Dask.

The runs are 1 s of the 5 deg/s step on the fixed-point firmware and the emulated
hardware, each with its own load inertia (so that each run builds its own plant, as in a
sweep). Three figures, each the min and median of ``repeats``:

* bare: ``simulate()`` called in this process, one run after the other;
* the same runs as sweep rows on a LocalCluster of 1 and of 2 single-threaded workers,
  timed from the first task handed to Dask to the last row back (the cluster started and
  its workers warmed beforehand, as a sweep does);
* the per-run overhead: (1-worker wall per run - bare wall per run) / bare wall per run;
* what the embedded cluster's TLS costs: the 2-worker figure again on plain TCP, the ratio
  of the two from the same run.
"""

from __future__ import annotations

import statistics
import time

import numpy as np

from gpcemu.campaigns import cluster
from gpcemu.campaigns.axes import RunSpec
from gpcemu.campaigns.rows import config_of, limit_blas_threads, run_batch
from gpcemu.campaigns.sweep import warm
from gpcemu.core.config import resolve
from gpcemu.core.simulate import simulate


def _runs(n: int) -> list[RunSpec]:
    return [
        RunSpec(i, i, 0, {"plant.inertia_factor": float(f)}, None)
        for i, f in enumerate(np.linspace(0.5, 2.0, n))
    ]


def _stats(xs: list[float]) -> dict:
    return {"min": min(xs), "median": statistics.median(xs)}


def sweep_throughput(n_runs: int = 400, repeats: int = 3) -> dict:
    """Runs per minute in process and on 1 and 2 workers; see the module text."""
    limit_blas_threads()
    base = resolve(
        "proposed",
        flags={"sim.controller": "fixed", "sim.plant": "emulated", "scenario.duration_s": 1.0},
    )
    runs = _runs(n_runs)
    warm(base)
    bare = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for r in runs:
            simulate(config_of(base, r))
        bare.append((time.perf_counter() - t0) / n_runs)
    out: dict = {"runs": n_runs, "simulated_s_per_run": 1.0, "bare_s_per_run": _stats(bare)}
    for name, workers, tls in (
        ("workers_1", 1, True),
        ("workers_2", 2, True),
        ("workers_2_plain_tcp", 2, False),
    ):
        t0 = time.perf_counter()
        with cluster.open_executor(workers, None, tls=tls) as client:
            start_s = time.perf_counter() - t0
            warm_s = cluster.warm_workers(client, warm, base)
            footprint = sorted(client.run(cluster.footprint_mib).values())
            size = cluster.batch_size(n_runs, workers, min(bare))
            batches = [runs[i : i + size] for i in range(0, n_runs, size)]
            walls = []
            for k in range(repeats):
                rows: list = []
                t1 = time.perf_counter()
                cluster.execute(
                    client, run_batch, base, batches, rows.extend, f"bench-{workers}-{k}"
                )
                walls.append((time.perf_counter() - t1) / n_runs)
                if len(rows) != n_runs or any(r["status"] != "ok" for r in rows):
                    raise RuntimeError("a bench sweep lost or failed rows")
        out[name] = {
            "s_per_run": _stats(walls),
            "runs_per_minute": {"max": 60 / min(walls), "median": 60 / statistics.median(walls)},
            "batch_runs": size,
            "cluster_start_s": start_s,
            "worker_warm_s": warm_s,
            "worker_footprint_mib": footprint[len(footprint) // 2],
        }
    w1, w2 = out["workers_1"]["s_per_run"], out["workers_2"]["s_per_run"]
    out["speedup_2_over_1"] = {
        "min_of_walls": w1["min"] / w2["min"],
        "median_of_walls": w1["median"] / w2["median"],
    }
    plain = out["workers_2_plain_tcp"]["s_per_run"]
    out["tls_over_plain_tcp_2_workers"] = {
        "min_of_walls": w2["min"] / plain["min"],
        "median_of_walls": w2["median"] / plain["median"],
    }
    out["overhead_1_worker_over_bare"] = {
        "min_of_walls": w1["min"] / out["bare_s_per_run"]["min"] - 1.0,
        "median_of_walls": w1["median"] / out["bare_s_per_run"]["median"] - 1.0,
    }
    return out


def markdown(r: dict) -> list[str]:
    """The bench report's section."""
    b, w1, w2 = r["bare_s_per_run"], r["workers_1"], r["workers_2"]
    return (
        [
            "",
            "## Campaign throughput (1 s step runs, fixed-point firmware, emulated hardware)",
            "",
            f"{r['runs']} runs, each its own load inertia; min and median of the repeats.",
            "",
            "| where | ms per run (min / median) | runs per minute (best / median) "
            "| runs per task |",
            "|---|---|---|---|",
            f"| in process, bare simulate() | {1e3 * b['min']:.3f} / {1e3 * b['median']:.3f} | "
            f"{60 / b['min']:.0f} / {60 / b['median']:.0f} | - |",
        ]
        + [
            f"| LocalCluster, {label} | "
            f"{1e3 * w['s_per_run']['min']:.3f} / "
            f"{1e3 * w['s_per_run']['median']:.3f} | {w['runs_per_minute']['max']:.0f} / "
            f"{w['runs_per_minute']['median']:.0f} | {w['batch_runs']} |"
            for label, w in (
                ("1 worker, TLS", w1),
                ("2 workers, TLS", w2),
                ("2 workers, plain TCP", r["workers_2_plain_tcp"]),
            )
        ]
        + [
            "",
            f"- the cluster's TLS against plain TCP (2 workers, time per run): "
            f"{r['tls_over_plain_tcp_2_workers']['min_of_walls']:.3f}x (min), "
            f"{r['tls_over_plain_tcp_2_workers']['median_of_walls']:.3f}x (median).",
            f"- 2 workers over 1: {r['speedup_2_over_1']['min_of_walls']:.2f}x (min), "
            f"{r['speedup_2_over_1']['median_of_walls']:.2f}x (median).",
            f"- overhead of a sweep row over a bare run (1 worker): "
            f"{100 * r['overhead_1_worker_over_bare']['min_of_walls']:.1f} % (min), "
            f"{100 * r['overhead_1_worker_over_bare']['median_of_walls']:.1f} % (median).",
            f"- cluster start {w2['cluster_start_s']:.2f} s (2 workers), worker warm-up from the "
            f"Numba cache {w2['worker_warm_s']:.2f} s (all workers at once).",
            f"- a warm worker's footprint (worker and nanny, resident): "
            f"{w2['worker_footprint_mib']:.0f} MiB (the --workers cap assumes "
            f"{cluster.WORKER_MIB} MiB).",
        ]
    )
