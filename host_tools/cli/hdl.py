"""``gpcemu hdl``: the FPGA PWM block's bundle."""

from __future__ import annotations

from gpcemu.cli import options as o
from gpcemu.cli.common import check_out_dir
from gpcemu.output import strict_json

HELP = (
    "the FPGA PWM block as Verilog: module, parameters, cocotb co-simulation against the "
    "emulator, lint and synthesis"
)
OPTIONS = (
    *o.COMMON,
    o.out("the FPGA bundle's folder", required=True),
    "--periods",
    o.seed("seed of the co-simulation stimulus", 1),
)


def run(args) -> int:
    from gpcemu.core.config import resolve
    from gpcemu.core.plan import rules  # at run: the configuration's rules load the design
    from gpcemu.fpga.bundle import SCRATCH, write_bundle
    from gpcemu.fpga.tools import lint, missing_tools, synth

    cfg = rules(resolve(args.preset, args.config, args.overrides))
    check_out_dir(args.out, SCRATCH)
    info = write_bundle(cfg, args.out, args.periods, args.seed)
    missing = missing_tools()
    if missing:
        info.update(lint=None, synth=None, tools_missing=missing)
    else:
        info.update(lint=lint(args.out), synth=synth(args.out))
    if args.json:
        print(strict_json.dumps(info))
        return 0
    print(
        f"gpcemu hdl: wrote {', '.join(info['files'])} to {args.out}; "
        f"`make -C {args.out} test` co-simulates it against the emulator"
    )
    if missing:
        print(
            f"  lint and synthesis skipped: {', '.join(missing)} not found "
            f"(make setup-tools installs them)"
        )
    else:
        print(f"  verilator --lint-only -Wall: {len(info['lint'])} warnings")
        for target, r in info["synth"].items():
            print(
                f"  yosys {target}: {r['flip_flops']} flip-flops, {r['luts']} LUT4"
                + (f", {r['carry']} carry cells" if r["carry"] else "")
            )
    return 0
