"""``gpcemu sweep``: a campaign of runs over axes of configuration keys, on Dask."""

from __future__ import annotations

from gpcemu.cli import options as o
from gpcemu.cli.common import base_flags, campaign_checks, campaign_kwargs
from gpcemu.output import strict_json

HELP = "a campaign: runs over axes of config keys, on Dask"
OPTIONS = (
    *o.COMMON,
    *o.BASE,
    o.Opt(
        "--grid",
        "a grid axis: a list of values or N values from A to B",
        metavar="KEY=V1,V2|A:B:N",
        repeat=True,
    ),
    o.Opt("--sample", "a sampled axis (with --samples)", metavar="KEY=LO:HI", repeat=True),
    "--samples",
    o.Opt(
        "--sampler",
        "how --sample axes are drawn (default lhs, or the sweep file's)",
        choices=o.SAMPLERS,
    ),
    "--seeds",
    o.seed("base seed (default gyro.seed)", None),
    o.Opt("--sweep", "a sweep file: [grid], [samples], [seeds]", metavar="FILE.toml"),
    o.out("the campaign's folder", required=True),
    *o.CAMPAIGN,
    "--max-runs",
)


def run(args) -> int:
    from gpcemu.campaigns.axes import SweepSpec, grid_axis, read_sweep_file, sampled_axis
    from gpcemu.campaigns.sweep import run_sweep
    from gpcemu.core.config import resolve
    from gpcemu.core.plan import rules  # at run: the configuration's rules load the design

    cfg = rules(resolve(args.preset, args.config, args.overrides, base_flags(args)))
    campaign_checks(args)
    spec = read_sweep_file(args.sweep) if args.sweep else SweepSpec(base_seed=cfg.gyro.seed)
    spec.grid += [grid_axis(t) for t in args.grid]
    spec.sampled += [sampled_axis(t) for t in args.sample]
    spec.samples = args.samples or spec.samples
    spec.sampler = args.sampler or spec.sampler
    spec.seeds = args.seeds or spec.seeds
    spec.max_runs = args.max_runs
    if args.seed is not None:
        spec.base_seed = args.seed
    info = run_sweep(cfg, spec, args.out, **campaign_kwargs(args))
    if args.json:
        print(strict_json.dumps(info))
    else:
        c, t = info["counts"], info["timing"]
        print(
            f"gpcemu sweep: {info['runs']} runs ({c['ok']} ok, {c['saturated']} saturated, "
            f"{c['failed']} failed) in {t['total_s']:.1f} s on {t['workers']} workers; "
            f"wrote {args.out}/{', '.join(info['files'])}"
        )
    return 0
