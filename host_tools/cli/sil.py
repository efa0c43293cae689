"""``gpcemu sil``: the generated C in the loop against the firmware."""

from __future__ import annotations

from gpcemu.cli.common import UsageError
from gpcemu.output import strict_json

HELP = "software-in-the-loop: the generated C against the firmware"
OPTIONS = ("--steps", "--controller", "--json")


def run(args) -> int:
    from gpcemu.handoff.silrun import run_sil

    controller = args.controller or "fixed"
    if controller == "float":
        raise UsageError(
            "--controller float: the float64 reference has no C handoff (allowed: fixed, "
            "the Q-format C, or float32, the single-precision C)"
        )
    res = run_sil(args.steps, controller)
    if args.json:
        print(strict_json.dumps(res))
    else:
        print(
            f"gpcemu sil ({res['controller']}): {res['steps']} steps, "
            f"{res['mismatches']} mismatches "
            f"(presets {', '.join(res['presets'])}; scenarios {', '.join(res['scenarios'])}"
            f" on the {' and '.join(res['plants'])} plants; inputs at the range limits)"
        )
        for part in res["parts"]:
            print(
                f"  {part['preset']:<12} {part['what']:<17} {part['steps']:>8} steps "
                f"{part['mismatches']:>3} mismatches"
            )
    return 0 if res["mismatches"] == 0 else 1
