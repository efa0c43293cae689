"""``gpcemu paper``'s section on the firmware's arithmetic: the Q-format step and the
single-precision step, each against the float64 reference, over the paper's runs.

For every configuration of the paper's runs, each firmware's closed loop and the
reference's run on the same emulated hardware (the same gyro noise realisation); the
code each writes to the FPGA is compared period by period: the largest difference,
where it occurred, and the RMS over every period of every run. Beside them: the
Q-format step's 32-bit saturations over the runs, the C28x models' cycles per ISR at the
paper's shape (``gpcemu.core.design.dsp_cost`` and ``fpu_cost``) and the data each
step's C keeps (table and state words, 32 bits each, exact from the C's layout).
"""

from __future__ import annotations

import math

import numpy as np

from gpcemu.core.design import dsp_cost, fpu_cost

FIRMWARES = (("fixed", "Q-format (int32)"), ("f32", "single precision (float32)"))


def _words(p: int, na1: int, nb: int, single: bool) -> tuple[int, int]:
    """(table words, state words) of the generated C of shape ``(p, na1, nb)``: the
    tables ``gpc_k``, ``gpc_F``, ``gpc_H`` (the scalars are immediates), the state struct
    (the Q-format one also counts 32-bit saturations)."""
    return p * (1 + na1 + nb), na1 + max(nb, 1) + (6 if single else 7)


def comparison(exps: list) -> dict:
    """The code differences from the float64 reference of each firmware, and its costs."""
    cases = [(e.key, c) for e in exps for c in e.cases if c.f32 is not None]
    out: dict = {"runs": len(cases), "periods": 0}
    for attr, _ in FIRMWARES:
        worst, where, sq, n = 0.0, "", 0.0, 0
        for key, c in cases:
            d = np.abs(getattr(c, attr).code - c.ref.code)
            if d.size and d.max() > worst:
                worst, where = float(d.max()), f"{key} / {c.label}"
            sq += float(np.sum(d * d))
            n += d.size
        out[attr] = {"max_code_diff": worst, "where": where, "rms_code_diff": math.sqrt(sq / n)}
        out["periods"] = n
    out["fixed"]["overflows"] = sum(int(c.fixed.metrics.get("overflows") or 0) for _, c in cases)
    return out


def costs(p: int, na1: int, nb: int) -> dict:
    """Cycles per ISR on the C28x models and the data words of each step's C."""
    q, f = dsp_cost.CostModel(), fpu_cost.FpuCostModel()
    qc = q.step_cycles(dsp_cost.step_op_counts(p, na1, nb)) + q.isr_cycles()
    fc = f.step_cycles(fpu_cost.step_op_counts_f32(p, na1, nb)) + f.isr_cycles()
    out = {}
    for attr, cyc, single in (("fixed", qc, False), ("f32", fc, True)):
        params, state = _words(p, na1, nb, single)
        out[attr] = {
            "isr_cycles": cyc,
            "budget_pct": 100.0 * cyc / dsp_cost.BUDGET_CYCLES,
            "table_words": params,
            "state_words": state,
        }
    return out


def section(exps: list, shape: tuple[int, int, int]) -> tuple[list[str], dict]:
    """The report's section and its data."""
    cmp = comparison(exps)
    cost = costs(*shape)
    lines = [
        "",
        "## Fixed point against single precision",
        "",
        f"Each firmware's code against the float64 reference's, period by period, over the "
        f"{cmp['runs']} configurations ({cmp['periods']} periods, the constrained ones "
        "included), each in its own closed loop on the same emulated hardware; the "
        "Q-format step's 32-bit saturations (words outside the range its formats were "
        "chosen for) summed over the runs. Costs at the paper's shape "
        f"(p = {shape[0]}, na + 1 = {shape[1]}, nb = {shape[2]}) on the C28x models of "
        "`gpcemu bench`; data in 32-bit words of each step's C (program size needs a C28x "
        "compiler, which is not here).",
        "",
        "| firmware | largest code difference | where | RMS code difference | "
        "32-bit saturations | ISR cycles | % of 1 ms | table words | state words |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for attr, name in FIRMWARES:
        m, c = cmp[attr], cost[attr]
        lines.append(
            f"| {name} | {m['max_code_diff']:.0f} | {m['where']} | {m['rms_code_diff']:.4g} | "
            f"{m.get('overflows', '-')} | {c['isr_cycles']:.0f} | {c['budget_pct']:.3f} | "
            f"{c['table_words']} | {c['state_words']} |"
        )
    return lines, {"comparison": cmp, "costs": cost}
