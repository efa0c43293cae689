"""What ``gpcemu tune`` shows: the objective's history, the Pareto plot (settling against
rocking residual at the nominal plant) and a report comparing the tuned parameters with
the base ones (the paper's ``proposed`` by default) on the robustness set and on every
experiment of ``gpcemu paper`` that has a ``proposed`` case (the experiments are handed
in by the caller)."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from gpcemu.campaigns.objective import Problem
from gpcemu.core.config import resolve
from gpcemu.core.simulate import simulate
from gpcemu.output.errors import ConfigError


def plot_history(trials, feasible, path: str) -> None:
    """Each trial's objective (feasible filled, infeasible open) and the running best."""
    fig, ax = plt.subplots(figsize=(7, 3.6))
    n = [t.number for t in trials if t.value is not None]
    v = [t.value for t in trials if t.value is not None]
    ok = [feasible(t) for t in trials if t.value is not None]
    ax.scatter(
        [a for a, f in zip(n, ok) if f], [b for b, f in zip(v, ok) if f], s=10, label="feasible"
    )
    ax.scatter(
        [a for a, f in zip(n, ok) if not f],
        [b for b, f in zip(v, ok) if not f],
        s=10,
        facecolors="none",
        edgecolors="C3",
        label="infeasible",
    )
    best, run = np.inf, []
    for t in trials:
        if t.value is not None and feasible(t):
            best = min(best, t.value)
        run.append(best)
    ax.step([t.number for t in trials], run, where="post", color="k", label="best feasible")
    finite = [b for b, f in zip(v, ok) if f]
    if finite:
        ax.set_ylim(min(finite) * 0.8, max(np.percentile(finite, 90), min(finite) * 2))
    ax.set_xlabel("trial")
    ax.set_ylabel("objective")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def _report_metric(t, i: int, m: str):
    rep = t.user_attrs.get("report") or []
    return rep[i][m] if i < len(rep) else None


def _settling_rocking(t):
    return _report_metric(t, 0, "settling_time_2pct_ms"), _report_metric(t, 1, "rate_amplitude_dps")


def plot_pareto(trials, feasible, base, best, path: str) -> None:
    """Settling time (nominal step) against rocking residual (nominal rocking) of the
    feasible trials, the non-dominated ones joined."""
    pts = []
    for t in trials:
        s, r = (
            _report_metric(t, 0, "settling_time_2pct_ms"),
            _report_metric(t, 1, "rate_amplitude_dps"),
        )
        if feasible(t) and s is not None and r is not None:
            pts.append((s, r, t.number))
    fig, ax = plt.subplots(figsize=(6, 4.2))
    if pts:
        a = np.array(pts)
        ax.scatter(a[:, 0], a[:, 1], s=10, alpha=0.6, label="feasible trials")
        order = a[np.argsort(a[:, 0])]
        front = [order[0]]
        for p in order[1:]:
            if p[1] < front[-1][1]:
                front.append(p)
        f = np.array(front)
        ax.plot(f[:, 0], f[:, 1], "k.-", label="Pareto front")
    base_lab = "base (trial 0)" + ("" if feasible(base) else ", infeasible")
    for t, mark, lab in ((base, "s", base_lab), (best, "*", f"best (trial {best.number})")):
        s, r = (
            _report_metric(t, 0, "settling_time_2pct_ms"),
            _report_metric(t, 1, "rate_amplitude_dps"),
        )
        if s is not None and r is not None:
            ax.scatter([s], [r], marker=mark, s=120, label=lab, zorder=5)
    ax.set_xlabel("2 % settling time, nominal step (ms)")
    ax.set_ylabel("rocking residual, nominal (deg/s)")
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def _fmt(v) -> str:
    return "-" if v is None else (f"{v:.4g}" if isinstance(v, float) else str(v))


def _paper(best_params: dict, experiments: list) -> list[dict]:
    sets = [f"{k}={v!r}" for k, v in best_params.items()]
    out = []
    for exp in experiments:
        for case in exp.cases:
            if case.preset != "proposed":
                continue
            flags = {**case.flags, "sim.controller": "fixed", "sim.plant": "emulated"}
            p = simulate(resolve("proposed", overrides=case.sets, flags=flags)).metrics
            try:  # the tuned parameters need not admit every case (a constrained step
                # whose iteration count no N certifies): the case says so, the report stands
                t, refused = _tuned(case.sets + sets, flags), {}
            except ConfigError as e:
                t, refused = {}, {"tuned_refused": str(e)}
            for m in exp.metrics:
                out.append(
                    {
                        "experiment": exp.key,
                        "case": case.label,
                        "metric": m,
                        "proposed": p.get(m),
                        "tuned": t.get(m),
                        **refused,
                    }
                )
    return out


def _tuned(sets: list[str], flags: dict) -> dict:
    return simulate(resolve("proposed", overrides=sets, flags=flags)).metrics


def report(
    problem: Problem, base, best, base_params: dict, best_params: dict, experiments: list
) -> dict:
    """``report.md`` and the paper comparison's rows; ``experiments`` are those of
    ``gpcemu.experiments.paper`` (handed in: the experiments sit above the campaigns)."""
    lines = [
        "# Tuning report",
        "",
        "## Parameters",
        "",
        "| key | base | tuned |",
        "|---|---:|---:|",
    ]
    lines += [f"| {k} | {_fmt(base_params[k])} | {_fmt(best_params[k])} |" for k in base_params]
    obj = " + ".join(f"{w:g}*{m}" for w, m in problem.objective)
    lines += [
        "",
        f"## The robustness set ({problem.aggregate} case of {obj})",
        "",
        f"Objective: base {_fmt(base.value)}, tuned {_fmt(best.value)} "
        + (f"({best.value / base.value:.3f} of the base)." if base.value else "(the base's is 0)."),
        "",
        "| condition | metric | base | tuned |",
        "|---|---|---:|---:|",
    ]
    for i, cond in enumerate(problem.conditions):
        lab = ", ".join(f"{k}={v}" for k, v in cond.items())
        for m in ("itse", "settling_time_2pct_ms", "overshoot_pct", "code_peak", "saturations"):
            b = (base.user_attrs.get("conditions") or [{}] * (i + 1))[i].get(m)
            lines.append(
                f"| {lab} | {m} | {_fmt(b)} | {_fmt(best.user_attrs['conditions'][i][m])} |"
            )
    rows = _paper(best_params, experiments)
    lines += [
        "",
        "## Every experiment of `gpcemu paper` with a `proposed` case",
        "",
        "Fixed-point firmware on the emulated hardware; `proposed` with the tuned "
        "parameters set. Fig. 3 compares corrections with q = 1 and has no `proposed` case.",
        "",
        "| experiment | case | metric | proposed | tuned |",
        "|---|---|---|---:|---:|",
    ]
    lines += [
        f"| {r['experiment']} | {r['case']} | {r['metric']} | {_fmt(r['proposed'])} | "
        f"{'refused' if 'tuned_refused' in r else _fmt(r['tuned'])} |"
        for r in rows
    ]
    refused = {
        (r["experiment"], r["case"]): r["tuned_refused"] for r in rows if "tuned_refused" in r
    }
    if refused:
        lines += ["", "Cases the tuned parameters are refused for:", ""]
        lines += [f"- {e} / {c}: {why}" for (e, c), why in refused.items()]
    return {"markdown": "\n".join(lines) + "\n", "experiments": rows}
