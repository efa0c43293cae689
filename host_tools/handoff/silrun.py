"""``gpcemu sil``: the generated C of every preset (and of the constrained step) in the
closed loop of every scenario, on the emulated hardware and on the ideal plant, and on
inputs at the range limits, against the Numba firmware; tolerance 0. With
``--controller float32``, the single-precision C against the single-precision firmware."""

from __future__ import annotations

from gpcemu.core.config import resolve
from gpcemu.handoff import cbuild, sil
from gpcemu.handoff.arithmetic import c_design
from gpcemu.handoff.vectors import limit_words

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
        d = c_design(base)
        cs = cbuild.build(d)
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
        meas, ref = limit_words(d, n_lim, seed=100 + k)
        first, bad = sil.open_loop(cs, d, meas, ref)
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
