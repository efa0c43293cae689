"""``gpcemu codegen``: the C handoff bundle for the DSP."""

from __future__ import annotations

from gpcemu.cli import options as o
from gpcemu.cli.common import UsageError, check_out_dir
from gpcemu.output import strict_json

HELP = (
    "C99 for the DSP: sources, test vectors, driver, Makefile (the Q-format step, or with "
    "--controller float32 the single-precision step)"
)
OPTIONS = (
    *o.COMMON,
    o.Opt(
        "--controller",
        "the firmware whose C it is (the float64 reference has none)",
        choices=("fixed", "float32"),
        config_key="sim.controller",
    ),
    o.out("the handoff bundle's folder", required=True),
    "--prove",
)


def run(args) -> int:
    from gpcemu.core.config import resolve
    from gpcemu.core.plan import plan, rules  # at run: the configuration's rules load the design

    flags = {"sim.controller": args.controller}
    cfg = rules(resolve(args.preset, args.config, args.overrides, flags))
    from gpcemu.handoff.bundle import SCRATCH, write_bundle

    check_out_dir(args.out, SCRATCH)
    plan(cfg)  # a design that does not quantise: exit 2, before anything is written

    if args.prove:
        from gpcemu.targets.prove import missing_frama_c

        if missing_frama_c():
            raise UsageError("--prove needs frama-c (allowed: install it, make setup-tools)")
    info = write_bundle(cfg, args.out)
    if args.prove:
        from gpcemu.targets.prove import MACHDEPS, prove

        info["proof"] = [prove(args.out, m) for m in MACHDEPS]
    if args.json:
        print(strict_json.dumps(info))
    else:
        print(
            f"gpcemu codegen: wrote {', '.join(info['files'])} ({info['vectors']} vectors) "
            f"to {args.out}; `make -C {args.out} test` builds and checks them"
        )
        for pr in info.get("proof", []):
            print(
                f"  Frama-C EVA, machine {pr['machdep']}: {pr['alarms']} alarms: "
                f"{pr['verdict']} for every input sequence (precision {pr['precision']}, "
                f"{pr['seconds']:.0f} s)"
            )
    proved = all(pr["alarms"] == 0 for pr in info.get("proof", []))
    return 0 if proved else 1
