"""What ``gpcemu tune`` minimises: an objective over a robustness set, and its constraints.

* The robustness set is a list of conditions, each a set of configuration values (a load
  inertia, a scenario): by default the 5 deg/s step at load inertia 0.5x, 1x and 2x.
* The objective is a weighted sum of metrics (``"itse"``, ``"itse + 1e-5*settling_time_2pct_ms"``),
  each term taken on the conditions whose scenario gives that metric (step metrics on step
  and square runs, rocking metrics on rocking runs), then the worst case (default) or the
  mean over the conditions. A term that does not come out (a step that never settles) makes
  the trial infeasible.
* The constraints (each feasible at <= 0): overshoot within ``max_overshoot_pct`` on every
  step condition, no code saturation and no 32-bit overflow on any condition; a design
  that does not quantise fails the trial.

>>> parse_objective("itse + 0.5*settling_time_2pct_ms")
[(1.0, 'itse'), (0.5, 'settling_time_2pct_ms')]
>>> applies("itse", "rocking"), applies("code_peak", "rocking"), applies("rate_rms_dps", "square")
(False, True, False)
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

from gpcemu.campaigns.rows import ROW_METRICS, limit_blas_threads, worker_name
from gpcemu.core.config import Config, with_values
from gpcemu.core.metrics import ROCKING_METRIC_NAMES, STEP_METRIC_NAMES
from gpcemu.core.simulate import simulate
from gpcemu.output.errors import ConfigError

AGGREGATES = ("worst", "mean")


def parse_objective(text: str) -> list[tuple[float, str]]:
    """``w1*metric1 + metric2 + ...`` as (weight, metric) pairs; weights are positive."""
    terms = []
    for part in text.split("+"):
        part = part.strip()
        w, _, name = part.rpartition("*")
        try:
            weight = float(w) if w else 1.0
        except ValueError:
            weight = float("nan")
        name = name.strip()
        if name not in ROW_METRICS or not (weight > 0 and math.isfinite(weight)):
            raise ConfigError(
                f"--objective term '{part}' (allowed: [weight*]metric, a positive weight and "
                f"one of {', '.join(ROW_METRICS)})"
            )
        terms.append((weight, name))
    return terms


def applies(metric: str, scenario: str) -> bool:
    """Whether a scenario gives the metric at all: the step metrics on step and square
    runs, the rocking metrics on rocking runs, the others (code peak, counts) on all."""
    if metric in STEP_METRIC_NAMES:
        return scenario != "rocking"
    if metric in ROCKING_METRIC_NAMES:
        return scenario == "rocking"
    return True


@dataclass
class Problem:
    """A tuning problem: base configuration, conditions, objective and constraints."""

    base: Config
    conditions: list[dict]
    objective: list[tuple[float, str]]
    aggregate: str = "worst"
    max_overshoot_pct: float = 2.0
    report_conditions: list[dict] = field(default_factory=list)

    def to_dict(self) -> dict:
        return {
            "conditions": self.conditions,
            "objective": self.objective,
            "aggregate": self.aggregate,
            "max_overshoot_pct": self.max_overshoot_pct,
            "report_conditions": self.report_conditions,
        }


def run_condition(base: Config, params: dict, cond: dict) -> dict:
    """The metrics of one condition with ``params`` set (raises if the design fails)."""
    cfg = with_values(base, {**cond, **params}, source="the tuner")
    m = simulate(cfg).metrics
    return {k: m.get(k) for k in ROW_METRICS} | {"scenario": cfg.scenario.name}


def score(problem: Problem, per_cond: list[dict]) -> tuple[float, list[float]]:
    """The objective and the constraint values of a trial's condition metrics."""
    values = []
    for m in per_cond:
        terms = [(w, m[name]) for w, name in problem.objective if applies(name, m["scenario"])]
        if not terms:
            continue
        if any(v is None or not math.isfinite(v) for _, v in terms):
            values.append(math.inf)
        else:
            values.append(sum(w * abs(v) for w, v in terms))
    if not values:
        raise ConfigError("--objective: no term applies to any condition of the set")
    obj = max(values) if problem.aggregate == "worst" else sum(values) / len(values)
    steps = [m for m in per_cond if m["scenario"] != "rocking"]
    overshoot = max((m["overshoot_pct"] or 0.0 for m in steps), default=0.0)
    cons = [
        overshoot - problem.max_overshoot_pct,
        float(sum(m["saturations"] or 0 for m in per_cond)),
        float(sum(m["overflows"] or 0 for m in per_cond)),
        0.0 if math.isfinite(obj) else 1.0,
    ]
    return obj, cons


CONSTRAINTS = ("overshoot_over_bound_pct", "saturations", "overflows", "objective_missing")


def evaluate(problem: Problem, params: dict) -> dict:
    """One trial: every condition and report condition run with ``params``. Never raises
    for a failing design: the result says why."""
    limit_blas_threads()
    t0 = time.perf_counter()
    out: dict = {"params": params, "worker": worker_name()}
    try:
        per = [run_condition(problem.base, params, c) for c in problem.conditions]
        out["conditions"] = per
        out["report"] = [run_condition(problem.base, params, c) for c in problem.report_conditions]
        out["objective"], out["constraints"] = score(problem, per)
        out["error"] = None
    except Exception as exc:  # the trial fails; the study goes on
        out["error"] = f"{type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else ''}"
    out["wall_s"] = time.perf_counter() - t0
    return out


def evaluate_batch(problem: Problem, batch: list[tuple[int, dict]]) -> list[dict]:
    """Trials ``(number, params)`` in order: the unit of work handed to a worker."""
    return [evaluate(problem, params) | {"number": n} for n, params in batch]
