"""The compiled loop releases the GIL: while one thread is inside it, Python runs on.

The measure is the longest stall the main thread sees while a simulation runs in another
thread, as a share of that simulation's time. A loop that held the GIL would stall the
main thread for the whole call (one compiled call runs every period), a share near 1;
one that releases it leaves only the operating system's time slices, a few milliseconds,
on a loaded machine as on an idle one. Wall time against free cores is not the measure:
CI saw two threads take as long as one after the other when the second core was busy.
"""

from __future__ import annotations

import itertools
import threading
import time

import pytest

from gpcemu.core import build
from gpcemu.core.config import resolve
from gpcemu.core.plan import plan
from gpcemu_emulator.hardware import HwSession


def _stall_share(advance) -> tuple[float, float]:
    """(longest gap between the main thread's steps, run time) while ``advance`` runs."""
    stamps: list[float] = []
    worker = threading.Thread(target=advance)
    t0 = time.perf_counter()
    worker.start()
    while worker.is_alive():
        stamps.append(time.perf_counter())
    t_run = time.perf_counter() - t0
    stamps = [t0, *stamps, t0 + t_run]
    return max(b - a for a, b in itertools.pairwise(stamps)), t_run


@pytest.mark.cores
def test_python_runs_on_while_another_thread_is_in_the_loop():
    cfg = resolve(
        flags={"sim.controller": "fixed", "scenario.name": "rocking", "scenario.duration_s": 600.0}
    )
    hw = build.hardware(cfg)
    _, sp, _ = build.scenario_signals(cfg)
    base = build.carrier_base_dps(cfg, hw, sp.size)

    def session():
        return HwSession(hw, plan(cfg).controller())

    session().advance(sp, base)  # compiled and cached tables
    shares = []
    for _ in range(3):
        s = session()
        gap_s, run_s = _stall_share(lambda s=s: s.advance(sp, base))
        assert run_s > 0.1, f"the run took {run_s:.3f} s: too short to see a stall"
        shares.append(gap_s / run_s)
    print("longest stall / run time:", shares)
    assert min(shares) < 0.25, shares
