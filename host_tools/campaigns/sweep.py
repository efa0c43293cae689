"""``gpcemu sweep``: every combination of the axes run on Dask, one table row per run.

Every combination is validated before anything runs. The rows are journalled as they
arrive (:mod:`gpcemu.campaigns.table`); the output folder (``results.parquet``,
``summary.md``, ``sweep.json``, ``base.toml``, the plots) appears whole when the last row
is in, through :func:`gpcemu.output.folders.output_folder`, which also keeps a second
command off the same folder.
"""

from __future__ import annotations

import contextlib
import os
import time
import uuid
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path

from gpcemu.campaigns import cluster
from gpcemu.campaigns.axes import RunSpec, SweepSpec, runs_of
from gpcemu.campaigns.rows import (
    ROW_METRICS,
    STATUSES,
    config_of,
    limit_blas_threads,
    run_batch,
    run_row,
)
from gpcemu.campaigns.sweep_plots import plot_sweep
from gpcemu.campaigns.table import (
    Journal,
    digest,
    discard,
    schema,
    to_table,
    write_table,
)
from gpcemu.core.config import Config, dump_toml, with_values
from gpcemu.core.plan import rules
from gpcemu.core.simulate import simulate
from gpcemu.output.errors import ConfigError
from gpcemu.output.folders import output_folder
from gpcemu.output.strict_json import dumps


def prepare(base: Config, spec: SweepSpec) -> list[RunSpec]:
    """Every run of the sweep, each point validated against ``base`` (a bad key or value
    anywhere raises ConfigError before anything runs) and its values coerced as the
    configuration holds them."""
    runs = runs_of(spec)
    coerced: dict[int, dict] = {}
    out = []
    for r in runs:
        if r.point not in coerced:
            try:
                cfg = rules(config_of(base, replace(r, seed=None)))
            except ConfigError as exc:
                where = ", ".join(f"{k}={v}" for k, v in r.values.items())
                raise ConfigError(f"sweep run {r.index} ({where}): {exc}") from None
            coerced[r.point] = {
                k: getattr(getattr(cfg, k.split(".")[0]), k.split(".")[1]) for k in r.values
            }
        out.append(replace(r, values=coerced[r.point]))
    return out


def journal_path(out: str) -> str:
    """The journal of a sweep writing ``out``: beside it, hidden."""
    t = Path(out).resolve()
    return str(t.parent / f".{t.name}.journal.jsonl")


def campaign_of(base: Config, runs: list) -> str:
    """The digest naming a sweep's campaign in its journal: its base and its runs."""
    return digest({"base": base.to_dict(), "runs": [[r.index, r.values, r.seed] for r in runs]})


def run_values(base: Config, runs: list) -> Callable[[int], dict]:
    """What the row of each run index must carry: its point, repeat, swept values and
    seed (a journalled row that claims the index checks against it)."""
    by_index = {r.index: r for r in runs}

    def expected(index: int) -> dict:
        r = by_index[index]
        seed = r.seed if r.seed is not None else r.values.get("gyro.seed", base.gyro.seed)
        return {"point": r.point, "repeat": r.repeat, **r.values, "gyro.seed": seed}

    return expected


def warm(base: Config) -> None:
    """A short run of the base configuration: compiles (or loads from the Numba cache) the
    kernels a row needs, so that the first batch does not pay for it."""
    limit_blas_threads()
    with contextlib.suppress(Exception):  # a base that does not run: its rows say why
        simulate(with_values(base, {"scenario.duration_s": 0.05}))


def run_sweep(
    base: Config,
    spec: SweepSpec,
    out: str,
    workers: int | None = None,
    scheduler: str | None = None,
    resume: bool = False,
    fresh: bool = False,
    batch: int | None = None,
    progress: bool = True,
    dashboard: bool = False,
) -> dict:
    """Run the sweep into ``out``; return what ``--json`` prints."""
    t_start = time.perf_counter()
    cluster.check_address(scheduler)
    runs = prepare(base, spec)
    swept = [a.key for a in spec.grid + spec.sampled]
    campaign = campaign_of(base, runs)
    jpath = journal_path(out)
    with output_folder(out) as tmp:
        if fresh:
            discard(jpath)
        journal = Journal(
            jpath, campaign, len(runs), resume, schema(swept), expected=run_values(base, runs)
        )
        resumed = len(journal.rows)
        todo = [r for r in runs if r.index not in journal.rows]
        timing: dict = {"resumed_rows": resumed}
        bar = cluster.progress_bar(len(runs), resumed, "run", "gpcemu sweep", progress)
        try:
            _execute(base, todo, journal, bar, timing, workers, scheduler, batch, dashboard)
        finally:
            bar.close()
            journal.close()
        info = _write_results(tmp, journal, spec, base, out, timing, t_start)
    discard(jpath)
    return info


def _execute(base, todo, journal, bar, timing, workers, scheduler, batch, dashboard) -> None:
    """The rows ``todo`` on the cluster (reached first if it is one's own; an embedded one
    started after the first row), each batch into ``journal`` as it returns."""
    with contextlib.ExitStack() as stack:

        def start():
            t0 = time.perf_counter()
            client = stack.enter_context(
                cluster.open_executor(workers, scheduler, dashboard=dashboard)
            )
            timing["cluster_start_s"] = time.perf_counter() - t0
            timing["dashboard"] = cluster.announce_dashboard(client, dashboard)
            return client

        # a cluster of one's own is reached first (an unreachable one fails at
        # once); an embedded one starts after the first row has run in this
        # process, which compiles the kernels once into the Numba cache its
        # workers then load (a run's time sizes the batches, too)
        # (the journal is written only once the cluster is reached)
        client = start() if scheduler else None
        first = []
        if todo:
            t0 = time.perf_counter()
            first = [run_row(base, todo[0])]
            timing["first_run_s"] = time.perf_counter() - t0
            todo = todo[1:]
        if client is None:
            client = start()
        bar.update(journal.add(first))
        nw = cluster.n_workers(client)
        timing["workers"] = 0 if isinstance(client, cluster.Serial) else nw
        timing["worker_warm_s"] = cluster.warm_workers(client, warm, base)
        run_s = [r["wall_s"] for r in journal.rows.values()] or [0.01]
        size = batch or cluster.batch_size(len(todo), nw, min(run_s))
        batches = [todo[i : i + size] for i in range(0, len(todo), size)]
        timing["batch_runs"] = size
        t0 = time.perf_counter()
        cluster.execute(
            client,
            run_batch,
            base,
            batches,
            lambda rows: bar.update(journal.add(rows)),
            f"gpcemu-sweep-{uuid.uuid4().hex[:8]}",
        )
        timing["runs_s"] = time.perf_counter() - t0


def _write_results(tmp, journal, spec: SweepSpec, base: Config, out, timing, t_start) -> dict:
    """The table, plots, summary, ``sweep.json`` and base configuration, written to
    ``tmp``; what ``--json`` prints."""
    swept = [a.key for a in spec.grid + spec.sampled]
    table = to_table(journal.rows.values(), schema(swept))
    write_table(table, os.path.join(tmp, "results.parquet"))
    rows = table.to_pylist()
    plots = plot_sweep(rows, spec, tmp)
    counts = {s: sum(r["status"] == s for r in rows) for s in STATUSES}
    timing["total_s"] = time.perf_counter() - t_start
    info = {
        "runs": len(rows),
        "counts": counts,
        "axes": spec.to_dict(),
        "out": out,
        "files": ["results.parquet", "summary.md", "sweep.json", "base.toml", *plots],
        "timing": timing,
    }
    with open(os.path.join(tmp, "summary.md"), "w") as fh:
        fh.write(summary(rows, spec, info))
    with open(os.path.join(tmp, "sweep.json"), "w") as fh:
        fh.write(dumps({**info, "base": base.to_dict()}))
    with open(os.path.join(tmp, "base.toml"), "w") as fh:
        fh.write(dump_toml(base, "the base configuration of the sweep (gpcemu sweep)"))
    return info


def _cell(v) -> str:
    if v is None:
        return "-"
    return f"{v:.6g}" if isinstance(v, float) else str(v)


def _rank_value(name: str, v):
    return abs(v) if name == "steady_state_error_dps" else v


def summary(rows: list[dict], spec: SweepSpec, info: dict) -> str:
    """``summary.md``: the counts, the best and worst run per metric, the failures."""
    swept = [a.key for a in spec.grid + spec.sampled]
    c = info["counts"]
    lines = [
        "# Sweep summary",
        "",
        f"{info['runs']} runs: {c['ok']} ok, {c['saturated']} saturated, {c['failed']} failed.",
        "",
        "Axes:",
        "",
    ]
    for a in spec.grid:
        lines.append(f"- `{a.key}` (grid): {', '.join(_cell(v) for v in a.values)}")
    for a in spec.sampled:
        lines.append(f"- `{a.key}` ({spec.sampler}, {spec.samples} samples): {a.lo:g} to {a.hi:g}")
    if spec.seeds:
        lines.append(f"- {spec.seeds} gyro-noise seeds per point (base seed {spec.base_seed})")
    lines += [
        "",
        "## Best and worst per metric",
        "",
        "Lower is better for every metric (the steady-state error by its magnitude); runs "
        "that failed are left out.",
        "",
        "| metric | best | run | worst | run |",
        "|---|---:|---|---:|---|",
    ]
    for m in ROW_METRICS:
        have = [r for r in rows if r.get(m) is not None and r["status"] != "failed"]
        if not have:
            continue
        best = min(have, key=lambda r: _rank_value(m, r[m]))
        worst = max(have, key=lambda r: _rank_value(m, r[m]))

        def where(r):
            return f"#{r['run_index']} " + ", ".join(f"{k}={_cell(r[k])}" for k in swept)

        lines.append(
            f"| {m} | {_cell(best[m])} | {where(best)} | {_cell(worst[m])} | {where(worst)} |"
        )
    bad = [r for r in rows if r["status"] != "ok"]
    lines += ["", "## Failed and saturated runs", ""]
    if not bad:
        lines.append("None.")
    else:
        lines += ["| run | values | status | message |", "|---|---|---|---|"]
        for r in bad[:100]:
            vals = ", ".join(f"{k}={_cell(r[k])}" for k in swept)
            lines.append(f"| {r['run_index']} | {vals} | {r['status']} | {r['message']} |")
        if len(bad) > 100:
            lines.append(f"\n({len(bad) - 100} more in results.parquet)")
    t = info["timing"]
    lines += [
        "",
        "## Timing",
        "",
        f"{t['total_s']:.1f} s in all; {t.get('workers', 0)} workers, "
        f"{t.get('batch_runs', 0)} runs per task; {t.get('resumed_rows', 0)} rows resumed "
        "from an interrupted sweep.",
        "",
    ]
    return "\n".join(lines)
