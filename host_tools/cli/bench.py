"""``gpcemu bench``: benchmarks that measure and report."""

from __future__ import annotations

import os

from gpcemu.cli import options as o
from gpcemu.cli.common import check_out_dir
from gpcemu.output import strict_json
from gpcemu.output.folders import output_folder

HELP = (
    "benchmarks: host time per step (Numba vs C), DSP cycle budget, the emulated loop's "
    "real-time factor"
)
OPTIONS = (
    "--seconds",
    "--repeats",
    "--campaign-runs",
    "--no-targets",
    "--avr-vectors",
    o.out("bench.json, bench.md here", default="out/bench"),
    "--json",
)


def run(args) -> int:
    check_out_dir(args.out)
    from gpcemu.experiments.bench import bench_all, markdown

    res = bench_all(
        args.seconds,
        args.repeats,
        on_targets=not args.no_targets,
        avr_vectors=args.avr_vectors,
        campaign_runs=args.campaign_runs,
    )
    md = markdown(res)
    with output_folder(args.out) as tmp:
        with open(os.path.join(tmp, "bench.json"), "w") as fh:
            fh.write(strict_json.dumps(res))
        with open(os.path.join(tmp, "bench.md"), "w") as fh:
            fh.write(md)
    if args.json:
        print(strict_json.dumps(res))
    else:
        print(md, end="")
        print(f"wrote {args.out}/bench.json and {args.out}/bench.md")
    return 0
