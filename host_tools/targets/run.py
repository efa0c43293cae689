"""``make targets``: the C handoff run where it will run, every bundle of :data:`BUNDLES`
on an AVR ATmega2560 in simavr (:mod:`gpcemu.targets.avr_sim`) and a Cortex-M4 bare
metal in QEMU (:mod:`gpcemu.targets.m4_qemu`), the bundle's sources unmodified, with the
static proof of :mod:`gpcemu.targets.prove` and the MISRA check of each.

``python -m gpcemu.targets.run`` (``make targets``) runs them for every preset and for
horizons 1 and 16, the constrained step and the single-precision step.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

import numpy as np

from gpcemu.core.config import resolve
from gpcemu.core.plan import plan_fixed
from gpcemu.handoff import misra
from gpcemu.handoff.bundle import write_bundle
from gpcemu.handoff.codegen import is_single_precision
from gpcemu.handoff.cycles import count_ops
from gpcemu.targets.avr_sim import avr_cycle_check, run_avr
from gpcemu.targets.common import ARM_TOOLS, AVR_TOOLS, missing
from gpcemu.targets.m4_qemu import run_cortex_m4
from gpcemu.targets.prove import prove

BUNDLES = {
    "conventional": ("conventional", []),
    "eps1.7": ("eps1.7", []),
    "proposed": ("proposed", []),
    "proposed-p1": ("proposed", ["controller.p=1"]),
    "proposed-p16": ("proposed", ["controller.p=16"]),
    "proposed-qp": ("proposed", ["controller.constraints=qp", "controller.envelope=step"]),
    "float32": ("proposed", ["sim.controller=float32"]),
    "float32-p16": ("proposed", ["sim.controller=float32", "controller.p=16"]),
    "float32-qp": (
        "proposed",
        ["sim.controller=float32", "controller.constraints=qp", "controller.envelope=step"],
    ),
}
"""The bundles ``make targets`` runs: every preset, horizons 1 and 16, the constrained
step with the envelope, and the single-precision step (on the Cortex-M4F only: the AVR
has no FPU)."""


def main(argv: list[str] | None = None) -> int:
    """``make targets``: every bundle on both targets, and the EVA proof
    (``--bundle NAME``, repeatable: only those)."""
    parser = argparse.ArgumentParser(prog="make targets", description=main.__doc__)
    parser.add_argument("--bundle", action="append", choices=list(BUNDLES), default=[])
    args = parser.parse_args(argv)
    chosen = {k: v for k, v in BUNDLES.items() if not args.bundle or k in args.bundle}
    gaps = missing(AVR_TOOLS) + missing(ARM_TOOLS) + missing(("cppcheck",))
    if gaps:
        print(f"make targets: missing {', '.join(gaps)} (make setup-tools installs them)")
        return 2
    bad = 0
    with tempfile.TemporaryDirectory(prefix="gpcemu-targets-") as tmp:
        for name, (preset, sets) in chosen.items():
            d = Path(tmp) / name
            cfg = resolve(preset, overrides=sets)
            write_bundle(cfg, str(d))
            runs = (run_cortex_m4,) if is_single_precision(d) else (run_avr, run_cortex_m4)
            for run in runs:
                res = run(d, Path(tmp) / f"{name}-{run.__name__}")
                obj = res.get("object")
                bad += 0 if res["passed"] and not (obj and obj["forbidden"]) else 1
                cyc = res.get("cycles")
                extra = (
                    f" by the kit, cycles a call min {cyc['min']} median {cyc['median']} "
                    f"max {cyc['max']} (mean {cyc['mean']:.0f})"
                    if cyc
                    else f", library calls: {res['library_calls'] or 'none'}"
                )
                if "kit" in res:
                    extra += (
                        f"; the kit: {res['kit']['vectors']} vectors, "
                        f"{res['kit']['mismatches']} mismatches, "
                        + ("passed" if res["kit"]["passed"] else "FAILED")
                    )
                if obj:
                    extra += (
                        f"; the step's object: {obj['single_precision_instructions']} of "
                        f"{obj['instructions']} instructions single precision, division "
                        f"or double: {', '.join(obj['forbidden']) or 'none'}"
                    )
                print(
                    f"{res['target']:<22} {name:<14} {res['vectors']} vectors compared, "
                    f"{res['mismatches']} mismatches{extra}",
                    flush=True,
                )
                if cyc:
                    z = np.zeros(4, np.int32)
                    qz, qq = plan_fixed(cfg).q_format()
                    chk = avr_cycle_check(d, count_ops(qz, z, z, qq), cyc)
                    print(
                        f"{'avr cycle model':<22} {name:<14} predicted "
                        f"{chk['predicted']:.0f}, measured {chk['measured_mean']:.0f} "
                        f"cycles (predicted/measured {chk['ratio']:.3f})",
                        flush=True,
                    )
            for machdep in ("x86_16", "x86_64"):
                pr = prove(d, machdep)
                bad += 0 if pr["alarms"] == 0 else 1
                print(
                    f"{'frama-c eva ' + machdep:<22} {name:<14} {pr['alarms']} alarms "
                    f"({pr['verdict']}, precision {pr['precision']}, {pr['seconds']:.0f} s)",
                    flush=True,
                )
            found, beyond = misra.findings(d), misra.findings(d, suppress=True)
            bad += 0 if not beyond else 1
            print(
                f"{'misra c:2012 cppcheck':<22} {name:<14} {len(beyond)} findings beyond "
                f"the {len(found)} documented deviation lines "
                f"(rules {', '.join(sorted({r for r, _, _ in found}))})",
                flush=True,
            )
    print(
        "make targets: "
        + ("all bit-exact, no alarm, MISRA as documented" if bad == 0 else f"{bad} failures")
    )
    return 0 if bad == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
