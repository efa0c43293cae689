"""The bench's host timing, for either arithmetic: variants of one step timed side by
side (alternating rounds on the same inputs, a warm-up round first, min and median of
the repeats: a ratio is quoted from one run), their inputs and their table."""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable

import numpy as np

from gpcemu.core.config import resolve
from gpcemu.core.simulate import simulate
from gpcemu.handoff import cbuild, sil
from gpcemu.handoff.arithmetic import CDesign
from gpcemu.handoff.replay import replay
from gpcemu_firmware import layout as L
from gpcemu_firmware import qp_layout as Q


def side_by_side(
    shaped: Callable[[], None],
    generic: Callable[[], None],
    c: Callable[[], None],
    n: int,
    repeats: int,
) -> dict:
    """ns per step of the three variants (each callable runs ``n`` steps), as the bench's
    rows report them, with the ratios to the C."""
    t: dict[str, list[float]] = {"shaped": [], "generic": [], "c": []}
    for i in range(repeats + 1):
        t0 = time.perf_counter()
        shaped()
        t1 = time.perf_counter()
        generic()
        t2 = time.perf_counter()
        c()
        t3 = time.perf_counter()
        if i > 0:  # the first round is the warm-up
            t["shaped"].append(t1 - t0)
            t["generic"].append(t2 - t1)
            t["c"].append(t3 - t2)
    ns = {k: [1e9 * x / n for x in v] for k, v in t.items()}
    return {
        "steps": n,
        "numba_ns_per_step": min(ns["shaped"]),
        "numba_ns_per_step_median": statistics.median(ns["shaped"]),
        "numba_generic_ns_per_step": min(ns["generic"]),
        "numba_generic_ns_per_step_median": statistics.median(ns["generic"]),
        "c_ns_per_step": min(ns["c"]),
        "c_ns_per_step_median": statistics.median(ns["c"]),
        "numba_over_c": min(ns["shaped"]) / min(ns["c"]),
        "numba_over_c_median": statistics.median(ns["shaped"]) / statistics.median(ns["c"]),
        "numba_generic_over_c": min(ns["generic"]) / min(ns["c"]),
    }


def host_step_times(d: CDesign, meas: np.ndarray, ref: np.ndarray, repeats: int = 5) -> dict:
    """Host time per step of the design ``d`` (either arithmetic) on its rate words,
    measured side by side on the same inputs, alternating: the Numba step compiled for
    its shape and inlined in its loop, the generic Numba step (shape read at run time)
    called from its loop, and the generated C (-O2 and the arithmetic's flags; its shape
    compiled in). Min and median of ``repeats`` each, after a warm-up round; every
    variant's codes are checked equal. The constrained step's "shaped" Numba step is
    compiled for its design (parameters as constants), as its C is."""
    cs = cbuild.build(d)
    prm, word = d.prm, d.prm.dtype
    meas, ref = np.ascontiguousarray(meas, word), np.ascontiguousarray(ref, word)
    n = meas.size
    codes = {k: np.zeros(n, np.int32) for k in ("shaped", "generic")}
    pred = np.zeros(n, word)
    st = lambda: np.zeros(L.ST_SIZE, word)
    if d.qp is None:
        shaped_loop = sil.shaped_run(*(int(prm[k]) for k in SHAPE))
        shaped = lambda: shaped_loop(st(), prm, meas, ref, codes["shaped"], pred)
        generic = lambda: replay(st(), prm, None, None, meas, ref, codes["generic"], pred, None)
    else:  # the C is compiled for its design: so is its Numba partner
        qp, qs = d.qp, lambda: np.zeros(Q.QS_SIZE, word)
        qp_loop = sil.design_qp_run(prm, qp)
        shaped = lambda: qp_loop(st(), qs(), meas, ref, codes["shaped"], pred)
        generic = lambda: replay(st(), prm, qs(), qp, meas, ref, codes["generic"], pred, None)
    out: dict = {}

    def c_run() -> None:
        out["code"], _ = cs.run(cs.new_state(), meas.view(np.int32), ref.view(np.int32))

    res = side_by_side(shaped, generic, c_run, n, repeats)
    code_c = out["code"]
    if not (np.array_equal(codes["shaped"], code_c) and np.array_equal(codes["generic"], code_c)):
        raise RuntimeError(f"the bench's {d.arithmetic.name} step variants disagree")
    return res


SHAPE = (L.PRM_P, L.PRM_NA1, L.PRM_NB, L.PRM_MODE)
"""The parameter words that give a step its shape (``sil.shaped_run``'s arguments)."""


def square_wave_inputs(controller: str, n: int) -> tuple[np.ndarray, np.ndarray]:
    """The bench's closed-loop inputs, deg/s: the square wave on the ideal plant under
    ``controller``, the measured rate and the set-point tiled to ``n`` steps."""
    run = simulate(
        resolve(
            flags={
                "scenario.name": "square",
                "sim.plant": "ideal",
                "sim.controller": controller,
                "scenario.duration_s": 4.0,
            }
        )
    )
    reps = -(-n // run.t_s.size)
    return np.tile(run.rate_meas_dps, reps)[:n], np.tile(run.rate_ref_dps, reps)[:n]


HOST_TABLE = [
    "| preset | steps | Numba shaped | Numba generic | C -O2 | shaped / C | generic / C |",
    "|---|---|---|---|---|---|---|",
]


def host_rows(rows: list[dict]) -> list[str]:
    """:data:`HOST_TABLE`'s rows for :func:`side_by_side` results (with ``preset``)."""
    return [
        f"| {r['preset']} | {r['steps']} | {r['numba_ns_per_step']:.1f} / "
        f"{r['numba_ns_per_step_median']:.1f} | {r['numba_generic_ns_per_step']:.1f} / "
        f"{r['numba_generic_ns_per_step_median']:.1f} | {r['c_ns_per_step']:.1f} / "
        f"{r['c_ns_per_step_median']:.1f} | {r['numba_over_c']:.3f} | "
        f"{r['numba_generic_over_c']:.2f} |"
        for r in rows
    ]
