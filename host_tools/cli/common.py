"""What the commands share: the configuration from the base options, the output check,
the number format of the text reports."""

from __future__ import annotations

from gpcemu.cli.options import UsageError
from gpcemu.output import strict_json
from gpcemu.output.folders import check_writable

__all__ = [
    "UsageError",
    "base_flags",
    "campaign_checks",
    "campaign_kwargs",
    "check_out_dir",
    "fmt",
    "metric_lines",
]


def check_out_dir(path: str | None, scratch: tuple[str, ...] = ()) -> None:
    """Refuse an ``--out`` that cannot be written, or holds what gpcemu did not write,
    before any work is done (``scratch``: what the bundle's own make adds)."""
    if path is not None:
        check_writable(path, scratch)


def fmt(v) -> str:
    """A metric as the text reports print it."""
    if v is None:
        return "-"
    return f"{v:.6g}" if isinstance(v, float) else str(v)


def metric_lines(metrics: dict) -> list[str]:
    """The metrics as the text report prints them, one a line; a value that is not finite
    is null (``-``) there and named on a last line, as ``--json`` names it.

    >>> metric_lines({"iae": 0.5, "itse": float("inf")})
    ['  iae   0.5', '  itse  -', '  non_finite: itse inf']
    """
    found: dict = {}
    clean = strict_json.clean(metrics, "", found)
    width = max(len(k) for k in clean)
    out = [f"  {k:<{width}}  {fmt(v)}" for k, v in clean.items()]
    if found:
        out.append("  non_finite: " + ", ".join(f"{k} {v}" for k, v in found.items()))
    return out


def base_flags(args) -> dict:
    """The configuration keys the base options set (None: not given)."""
    return {
        "scenario.name": args.scenario,
        "sim.controller": args.controller,
        "sim.plant": args.plant,
        "scenario.duration_s": args.duration,
    }


def campaign_checks(args) -> None:
    """The combinations of campaign options that are refused, and the output folder."""
    if args.workers is not None and args.scheduler:
        raise UsageError("--workers with --scheduler (allowed: one of them)")
    if args.resume and args.fresh:
        raise UsageError("--resume with --fresh (allowed: one of them)")
    if args.dashboard and args.scheduler:
        raise UsageError("--dashboard with --scheduler (allowed: your cluster's own dashboard)")
    if args.dashboard and args.workers == 0:
        raise UsageError("--dashboard with --workers 0 (allowed: a cluster to show)")
    from gpcemu.campaigns import cluster

    if args.dashboard and not cluster.has_dashboard():
        raise UsageError("--dashboard needs bokeh (allowed: pip install bokeh, or no --dashboard)")
    cluster.check_workers(args.workers)
    check_out_dir(args.out)


def campaign_kwargs(args) -> dict:
    """Where and how a campaign runs, from the campaign options (as ``run_sweep`` and
    ``run_tune`` take them)."""
    return {
        "batch": args.batch,
        "workers": args.workers,
        "scheduler": args.scheduler,
        "resume": args.resume,
        "fresh": args.fresh,
        "progress": not args.no_progress,
        "dashboard": args.dashboard,
    }
