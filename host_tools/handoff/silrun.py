"""``gpcemu sil``: the generated C of every preset (and of the constrained step) in the
closed loop of every scenario, on the emulated hardware and on the ideal plant, and on
inputs at the range limits, against the Numba firmware; tolerance 0. With
``--controller float32``, the single-precision C against the single-precision firmware."""

from __future__ import annotations

from gpcemu.core import build
from gpcemu.core.config import resolve
from gpcemu.core.design.quantize import quantize
from gpcemu.core.design.quantize_qp import quantize_qp
from gpcemu.handoff import cbuild, sil
from gpcemu.handoff.bundle import limit_inputs
from gpcemu.handoff.bundle_f32 import limit_inputs_f32

DESIGNS = {
    "conventional": ("conventional", []),
    "eps1.7": ("eps1.7", []),
    "proposed": ("proposed", []),
    "proposed-qp": ("proposed", ["controller.constraints=qp", "controller.envelope=step"]),
}
"""The designs checked: every preset, and the constrained step with its envelope."""
PRESETS = tuple(DESIGNS)
SCENARIOS = ("step", "square", "rocking")
PLANTS = ("emulated", "ideal")


def run_sil(steps: int, controller: str = "fixed") -> dict:
    """Spread ``steps`` over presets x scenarios x plants (90 %) and limit inputs (10 %);
    ``controller = "float32"``: the single-precision C against its firmware."""
    single = controller == "float32"
    n_loops = len(DESIGNS) * len(SCENARIOS) * len(PLANTS)
    per_loop = max(10, int(0.9 * steps) // n_loops)
    left = max(10 * len(DESIGNS), steps - per_loop * n_loops)
    parts = []
    for k, name in enumerate(DESIGNS):
        preset, sets = DESIGNS[name]
        base = resolve(preset, overrides=sets, flags={"sim.controller": controller})
        prm32 = qp32 = qz = qq = None
        if single:
            ctrl = build.controller(base)
            prm32, qp32 = ctrl.prm, ctrl.qp
            cs = cbuild.build_f32(prm32, qp32=qp32)
        else:
            qz = quantize(base)
            qq = quantize_qp(base, qz) if base.controller.constraints == "qp" else None
            cs = cbuild.build(qz, qq=qq)
        for plant in PLANTS:
            for scenario in SCENARIOS:
                cfg = resolve(
                    preset,
                    overrides=sets,
                    flags={
                        "scenario.name": scenario,
                        "sim.plant": plant,
                        "sim.controller": "float32" if single else "fixed",
                        "scenario.duration_s": per_loop * 1e-3,
                    },
                )
                loop = sil.closed_loop if plant == "ideal" else sil.emulated_closed_loop
                first, bad, codes = loop(cs, cfg)
                parts.append(
                    {
                        "preset": name,
                        "what": f"{scenario}/{plant}",
                        "steps": int(codes.size),
                        "mismatches": bad,
                        "first_mismatch": first if bad else None,
                    }
                )
        n_lim = left // len(DESIGNS) + (left % len(DESIGNS) if k == len(DESIGNS) - 1 else 0)
        if prm32 is not None:
            meas, ref = limit_inputs_f32(n_lim, base.firmware.rate_fullscale_dps, seed=100 + k)
            first, bad = sil.open_loop_f32(cs, prm32, meas, ref, qp32)
        else:
            assert qz is not None
            meas, ref = limit_inputs(n_lim, qz, seed=100 + k)
            first, bad = sil.open_loop(cs, qz, meas, ref, qq)
        parts.append(
            {
                "preset": name,
                "what": "limits",
                "steps": int(meas.size),
                "mismatches": bad,
                "first_mismatch": first if bad else None,
            }
        )
    return {
        "steps": sum(p["steps"] for p in parts),
        "mismatches": sum(p["mismatches"] for p in parts),
        "controller": controller,
        "presets": list(DESIGNS),
        "scenarios": list(SCENARIOS),
        "plants": list(PLANTS),
        "parts": parts,
    }
