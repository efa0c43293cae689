"""``gpcemu tune``: search the controller's parameters with Optuna on Dask.

The search is Optuna's TPE sampler (seeded, multivariate, with the constraints of
:mod:`gpcemu.campaigns.objective`), driven ask-and-tell: a round asks ``batch`` trials,
runs them as Dask tasks in parallel, and tells their results in trial order, so that the
sequence of trials depends on the seed and the batch only, not on how many workers there
are or which finishes first. The first trial is the base configuration's own parameters
(by default the paper's ``proposed``), the yardstick the others are measured against.

A resumed study is the uninterrupted study. Only completed trials are journalled (a
:class:`~gpcemu.campaigns.table.Journal` beside the output folder, one checked row per
trial, keyed by its number, written as it completes); the study itself lives in memory.
``--resume`` builds it again from the seed: the same rounds are asked of the same seeded
sampler, and a trial the journal holds is told its recorded result instead of being run
(its parameters checked against the journal's), so the trials asked but not told when the
tune stopped are asked again, identically, and run. Interrupted at any instant, by SIGTERM
or SIGKILL, and resumed, a tune gives the trials table of the tune run through, value for
value (apart from the machine columns, ``worker`` and ``wall_s``). The folder
(``best.toml``, ``trials.parquet``, ``history.png``, ``pareto.png``, ``report.md``,
``tune.json``) appears whole at the end.
"""

from __future__ import annotations

import os
import time
import uuid
from dataclasses import dataclass
from pathlib import Path

import pyarrow as pa

from gpcemu.campaigns import cluster
from gpcemu.campaigns.objective import CONSTRAINTS, Problem, evaluate, evaluate_batch
from gpcemu.campaigns.table import Journal, digest, discard, write_table
from gpcemu.campaigns.tune_report import plot_history, plot_pareto, report
from gpcemu.core.config import SPECS, Config, dump_toml, with_values
from gpcemu.output.errors import ConfigError
from gpcemu.output.folders import output_folder
from gpcemu.output.strict_json import clean, dumps


@dataclass(frozen=True)
class Param:
    """A searched key and its range; ``log`` searches its logarithm."""

    key: str
    lo: float
    hi: float
    log: bool = False

    @property
    def integer(self) -> bool:
        return SPECS[self.key].kind is int


SEARCH = (
    Param("controller.alpha", 0.5, 0.95),
    Param("controller.q_slope", 0.0, 2.0),
    Param("controller.eps_slope", 0.0, 6.0),
    Param("controller.lam", 1e-7, 1e-5, log=True),
    Param("controller.p", 3, 12),
)
"""The default search space: the softening, both weight slopes, the control weight and
the horizon."""


STARTUP_TRIALS = 20
"""Random trials before TPE models the space. Measured with the default set and 200
trials: with Optuna's default of 10, one seed in five (seeds 1-5) ended at 0.63-0.86 of
``proposed``'s objective; with 20, all five ended at 0.525-0.552."""


def of_base(value: float, base: float) -> float | None:
    """``value`` as a fraction of the base's objective (None where the base's is 0)."""
    return None if base == 0 else value / base


def param(text: str) -> Param:
    """``KEY=LO:HI`` (``KEY=LO:HI:log`` for a logarithmic range) of a numeric key of the
    controller: the tuner tunes the controller, and its ``best.toml`` is a tuning."""
    key, _, body = text.partition("=")
    key, parts = key.strip(), body.split(":")
    if key not in SPECS or SPECS[key].kind not in (int, float) or not key.startswith("controller."):
        raise ConfigError(
            f"--param '{text}' (allowed: KEY=LO:HI[:log], a numeric controller.* key: "
            f"the tuner searches the controller)"
        )
    try:
        lo, hi = float(parts[0]), float(parts[1])
    except (ValueError, IndexError):
        raise ConfigError(f"--param '{text}' (allowed: KEY=LO:HI[:log])") from None
    log = len(parts) == 3 and parts[2] == "log"
    if len(parts) > 3 or (len(parts) == 3 and not log) or not lo < hi or (log and lo <= 0):
        raise ConfigError(f"--param '{text}' (allowed: LO < HI, and LO > 0 for :log)")
    return Param(key, lo, hi, log)


def _suggest(trial, p: Param):
    if p.integer:
        return trial.suggest_int(p.key, int(p.lo), int(p.hi), log=p.log)
    return trial.suggest_float(p.key, p.lo, p.hi, log=p.log)


def _constraints(trial) -> list[float]:
    return trial.user_attrs.get("constraints", [1.0] * len(CONSTRAINTS))


def journal_path(out: str) -> str:
    t = Path(out).resolve()
    return str(t.parent / f".{t.name}.tune.jsonl")


TRIAL_SCHEMA = pa.schema(
    [("number", pa.int64()), ("objective", pa.float64()), ("error", pa.string())]
)
"""The checked columns of a journalled trial (the rest is covered by its checksum)."""


def _new_study(seed: int):
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    sampler = optuna.samplers.TPESampler(
        seed=seed, multivariate=True, constant_liar=True, n_startup_trials=STARTUP_TRIALS
    )
    return optuna.create_study(study_name="gpcemu-tune", sampler=sampler, direction="minimize")


def _recorded(res: dict) -> dict:
    """A trial's result as journalled and told: strict JSON (a non-finite number is
    null), the objective of a run that failed to give one the worst (1e300)."""
    out = clean(res)
    if out.get("error") is None and out.get("objective") is None:
        out["objective"] = 1e300
    return out


def _tell(study, trial, res: dict) -> None:
    from optuna.trial import TrialState

    for k in ("conditions", "report", "error", "worker", "wall_s"):
        trial.set_user_attr(k, res.get(k))
    if res["error"] is not None:
        study.tell(trial, state=TrialState.FAIL)
        return
    trial.set_user_attr("constraints", res["constraints"])
    for name, v in zip(CONSTRAINTS, res["constraints"]):
        trial.set_constraint(name, v)  # the sampler models feasibility from these
    study.tell(trial, res["objective"])


def _feasible(t) -> bool:
    return t.value is not None and all(c <= 0 for c in _constraints(t))


def run_tune(
    problem: Problem,
    space: list[Param],
    out: str,
    trials: int = 200,
    seed: int = 1,
    batch: int = 8,
    workers: int | None = None,
    scheduler: str | None = None,
    resume: bool = False,
    fresh: bool = False,
    progress: bool = True,
    paper_experiments: list | None = None,
    dashboard: bool = False,
) -> dict:
    """Tune into ``out``; return what ``--json`` prints. ``paper_experiments`` (those of
    ``gpcemu.experiments.paper_cases.experiments()``) are compared in the report."""

    t_start = time.perf_counter()
    cluster.check_address(scheduler)
    base_params = _base_params(problem, space)
    campaign = digest(
        {
            "base": problem.base.to_dict(),
            "problem": problem.to_dict(),
            "space": [vars(p) for p in space],
            "seed": seed,
            "batch": batch,
        }
    )
    jpath = journal_path(out)
    with output_folder(out) as tmp:
        if fresh:
            discard(jpath)
        journal = Journal(jpath, campaign, trials, resume, TRIAL_SCHEMA, "number")
        study = _new_study(seed)
        study.enqueue_trial(base_params)
        resumed = len(journal.rows)
        bar = cluster.progress_bar(trials, resumed, "trial", "gpcemu tune", progress)
        t0 = time.perf_counter()
        try:
            with cluster.open_executor(workers, scheduler, dashboard=dashboard) as client:
                timing: dict = {"cluster_start_s": time.perf_counter() - t0}
                timing["dashboard"] = cluster.announce_dashboard(client, dashboard)
                timing["workers"] = (
                    0 if isinstance(client, cluster.Serial) else cluster.n_workers(client)
                )
                timing["worker_warm_s"] = cluster.warm_workers(
                    client, evaluate, problem, base_params
                )
                t0 = time.perf_counter()
                spread = max(timing["workers"], 1)
                while (done := len(study.trials)) < trials:
                    n = min(batch, trials - done)
                    _round(study, journal, client, problem, space, n, bar, spread)
                timing["trials_s"] = time.perf_counter() - t0
        finally:
            bar.close()
            journal.close()
        info = _write(study, problem, space, base_params, tmp, out, paper_experiments or [])
        timing["total_s"] = time.perf_counter() - t_start
        info["timing"] = timing
        info["resumed_trials"] = resumed
        with open(os.path.join(tmp, "tune.json"), "w") as fh:
            fh.write(dumps(info))
    discard(jpath)
    return info


def _base_params(problem: Problem, space: list[Param]) -> dict:
    """The base's own values of the searched keys (the first trial), refusing a space that
    leaves them out or a robustness condition on a searched key."""
    base_params = {p.key: getattr(problem.base.controller, p.key.split(".")[1]) for p in space}
    searched = {p.key for p in space}
    for cond in problem.conditions:  # a robustness condition a trial would override
        clash = sorted(searched & set(cond))
        if clash:
            raise ConfigError(
                f"--robust {clash[0]} is a searched parameter: each trial sets it "
                f"(allowed: a condition on a key --param does not search)"
            )
    for p in space:  # the base's own values must be inside the ranges searched
        if not p.lo <= base_params[p.key] <= p.hi:
            raise ConfigError(
                f"--param {p.key}={p.lo:g}:{p.hi:g} leaves out the base value "
                f"{base_params[p.key]:g} (allowed: a range that contains it)"
            )
    return base_params


def _round(
    study, journal: Journal, client, problem: Problem, space, n: int, bar, workers: int
) -> None:
    """Ask ``n`` trials, run those the journal does not hold (spread over ``workers``),
    tell all in trial order."""
    asked = [study.ask() for _ in range(n)]
    work = [(t.number, {p.key: _suggest(t, p) for p in space}) for t in asked]
    results: dict[int, dict] = {}
    todo = []
    for number, params in work:
        row = journal.rows.get(number)
        if row is not None and row.get("params") == params:
            results[number] = row
        else:  # not journalled (or journalled with other parameters: run again)
            journal.rows.pop(number, None)
            todo.append((number, params))
    if todo:
        per_task = max(1, -(-len(todo) // (2 * workers)))
        chunks = [todo[i : i + per_task] for i in range(0, len(todo), per_task)]

        def got(rows):
            rows = [_recorded(r) for r in rows]
            journal.add(rows)
            results.update({r["number"]: r for r in rows})
            bar.update(len(rows))

        cluster.execute(
            client, evaluate_batch, problem, chunks, got, f"gpcemu-tune-{uuid.uuid4().hex[:8]}"
        )
    for t in asked:  # in trial order: the study does not depend on timing
        _tell(study, t, results[t.number])


def _trials_table(study, space: list[Param], problem: Problem) -> pa.Table:
    cols: dict[str, list] = {"number": [], "state": [], "feasible": [], "objective": []}
    for p in space:
        cols[p.key] = []
    for c in CONSTRAINTS:
        cols[c] = []
    labels = [_label(c) for c in problem.conditions]
    rep = [_label(c) for c in problem.report_conditions]
    metric_cols = [
        (f"{lab} {m}", i, m, "conditions")
        for i, lab in enumerate(labels)
        for m in ("itse", "settling_time_2pct_ms", "overshoot_pct", "code_peak")
    ]
    metric_cols += [
        (f"report {lab} {m}", i, m, "report")
        for i, lab in enumerate(rep)
        for m in ("settling_time_2pct_ms", "rate_amplitude_dps")
    ]
    for name, *_ in metric_cols:
        cols[name] = []
    cols.update(error=[], worker=[], wall_s=[])
    for t in study.trials:
        cols["number"].append(t.number)
        cols["state"].append(t.state.name)
        cols["feasible"].append(_feasible(t))
        cols["objective"].append(t.value)
        for p in space:
            cols[p.key].append(t.params.get(p.key))
        cons = t.user_attrs.get("constraints") or [None] * len(CONSTRAINTS)
        for c, v in zip(CONSTRAINTS, cons):
            cols[c].append(v)
        for name, i, m, part in metric_cols:
            per = t.user_attrs.get(part) or []
            cols[name].append(per[i][m] if i < len(per) and per[i][m] is not None else None)
        for k in ("error", "worker", "wall_s"):
            cols[k].append(t.user_attrs.get(k))
    return pa.table(cols)


def _label(cond: dict) -> str:
    return ",".join(f"{k.split('.')[1]}={v}" for k, v in cond.items())


def _write(
    study, problem: Problem, space, base_params: dict, tmp: str, out: str, experiments: list
) -> dict:
    trials = [t for t in study.trials if t.value is not None]
    feasible = [t for t in trials if _feasible(t)]
    if not trials:
        raise ConfigError("no trial completed (allowed: a design that quantises)")
    # the best feasible trial; with none, the one that violates the constraints least
    best = (
        min(feasible, key=lambda t: t.value)
        if feasible
        else min(trials, key=lambda t: sum(max(c, 0.0) for c in _constraints(t)))
    )
    first = study.trials[0]
    best_params = {p.key: best.params[p.key] for p in space}
    tuned = with_values(problem.base, best_params, source="the tuner")
    base_obj = first.value
    ratio = of_base(best.value, base_obj)
    of_it = "the base's is 0" if ratio is None else f"{ratio:.3f} of it"
    header = (
        f"tuned by gpcemu tune: trial {best.number} of {len(study.trials)}, "
        f"objective {best.value:.6g} against {base_obj:.6g} for the base parameters "
        f"({of_it})" + ("" if feasible else "\nNOT FEASIBLE: no trial met the constraints")
    )
    with open(os.path.join(tmp, "best.toml"), "w") as fh:
        fh.write(dump_toml(tuned, header))
    write_table(_trials_table(study, space, problem), os.path.join(tmp, "trials.parquet"))
    plot_history(study.trials, _feasible, os.path.join(tmp, "history.png"))
    plot_pareto(trials, _feasible, first, best, os.path.join(tmp, "pareto.png"))
    rep = report(problem, first, best, base_params, best_params, experiments)
    with open(os.path.join(tmp, "report.md"), "w") as fh:
        fh.write(rep["markdown"])
    return {
        "out": out,
        "trials": len(study.trials),
        "feasible": len(feasible),
        "best": {
            "number": best.number,
            "objective": best.value,
            "params": best_params,
            "feasible": bool(feasible),
        },
        "base": {"objective": base_obj, "params": base_params, "feasible": _feasible(first)},
        "ratio": ratio,
        "best_conditions": best.user_attrs["conditions"],
        "base_conditions": first.user_attrs.get("conditions"),
        "paper": rep["experiments"],
        "files": [
            "best.toml",
            "trials.parquet",
            "history.png",
            "pareto.png",
            "report.md",
            "tune.json",
        ],
    }


def base_problem(
    base: Config, objective, aggregate: str, max_overshoot: float, conditions
) -> Problem:
    """A :class:`Problem` with the nominal rocking and step runs for the Pareto plot."""
    nominal = base.plant.inertia_factor
    report_conditions = [
        {"scenario.name": "step", "plant.inertia_factor": nominal},
        {"scenario.name": "rocking", "plant.inertia_factor": nominal},
    ]
    return Problem(base, conditions, objective, aggregate, max_overshoot, report_conditions)
