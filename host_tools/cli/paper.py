"""``gpcemu paper``: the paper's experiments, report, figures."""

from __future__ import annotations

import os

from gpcemu.cli import options as o
from gpcemu.cli.common import check_out_dir
from gpcemu.output.folders import output_folder

HELP = "reproduce the paper's experiments: report.md, paper.json, figures"
OPTIONS = (o.out("output folder", default="out/paper"),)


def run(args) -> int:
    check_out_dir(args.out)
    from gpcemu.experiments.paper import run_paper

    with output_folder(args.out) as tmp:
        run_paper(tmp)
    with open(os.path.join(args.out, "report.md")) as fh:
        print(fh.read(), end="")
    print(f"wrote {args.out}/report.md, paper.json and the figures")
    return 0
