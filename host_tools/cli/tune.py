"""``gpcemu tune``: Optuna TPE over a robustness set, ask-and-tell on Dask."""

from __future__ import annotations

import sys

from gpcemu.cli import options as o
from gpcemu.cli.common import UsageError, base_flags, campaign_checks, campaign_kwargs, fmt
from gpcemu.output import strict_json
from gpcemu_emulator.names import SCENARIOS

HELP = "search controller parameters (Optuna TPE on Dask) over a robustness set"
OPTIONS = (
    *o.COMMON,
    o.OPTS["--scenario"],
    o.with_default("--controller", "fixed"),
    o.with_default("--plant", "emulated"),
    o.OPTS["--duration"],
    o.Opt("--objective", "[w*]metric + ...", default="itse"),
    "--aggregate",
    o.Opt(
        "--robust",
        "a condition axis of the robustness set (default plant.inertia_factor=0.5,1,2)",
        metavar="KEY=V1,V2",
        repeat=True,
    ),
    o.Opt("--scenarios", "scenarios of the set, comma-separated", default="step"),
    "--max-overshoot",
    o.Opt(
        "--param",
        "a searched key and its range (replaces its default range, or adds it)",
        metavar="KEY=LO:HI[:log]",
        repeat=True,
    ),
    "--trials",
    o.seed("the sampler's seed", 1),
    o.out("the campaign's folder", required=True),
    *(x for x in o.CAMPAIGN if x != "--batch"),
    o.with_default("--batch", 8),
)


def run(args) -> int:
    import itertools

    from gpcemu.campaigns.axes import grid_axis
    from gpcemu.campaigns.objective import parse_objective
    from gpcemu.campaigns.tune import SEARCH, base_problem, param, run_tune
    from gpcemu.core.config import resolve, with_values
    from gpcemu.core.plan import rules  # at run: the configuration's rules load the design
    from gpcemu.experiments.paper_cases import experiments

    cfg = rules(resolve(args.preset, args.config, args.overrides, base_flags(args)))
    campaign_checks(args)
    scen = [x.strip() for x in args.scenarios.split(",")]
    if not scen or any(x not in SCENARIOS for x in scen):
        raise UsageError(f"--scenarios '{args.scenarios}' (allowed: {', '.join(SCENARIOS)})")
    axes = [grid_axis(t, "--robust") for t in args.robust or ["plant.inertia_factor=0.5,1,2"]]
    conditions = [
        dict(c) | {"scenario.name": sc}
        for c in itertools.product(*(tuple((a.key, v) for v in a.values) for a in axes))
        for sc in scen
    ]
    for c in conditions:  # every condition of the set is a valid configuration
        rules(with_values(cfg, c, source="--robust"))
    space = {p.key: p for p in SEARCH}
    space.update({p.key: p for p in map(param, args.param)})
    problem = base_problem(
        cfg, parse_objective(args.objective), args.aggregate, args.max_overshoot, conditions
    )
    info = run_tune(
        problem,
        list(space.values()),
        args.out,
        trials=args.trials,
        seed=args.seed,
        paper_experiments=experiments(),
        **campaign_kwargs(args),
    )
    if args.json:
        print(strict_json.dumps(info))
    else:
        b = info["best"]
        print(
            f"gpcemu tune: {info['trials']} trials ({info['feasible']} feasible); best trial "
            f"{b['number']}: objective {b['objective']:.6g}, {info['ratio']:.3f} of the base's "
            f"{info['base']['objective']:.6g}"
        )
        for k, v in b["params"].items():
            print(f"  {k} = {fmt(v)} (base {fmt(info['base']['params'][k])})")
        print(f"wrote {args.out}/{', '.join(info['files'])}")
    if not info["best"]["feasible"]:
        print(
            "gpcemu tune: no trial met the constraints; best.toml is the least violating "
            "(more --trials or wider --param ranges)",
            file=sys.stderr,
        )
        return 1
    return 0
