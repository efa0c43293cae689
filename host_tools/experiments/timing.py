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
