"""The compiled loops release the GIL: two threads run two simulations at once."""

from __future__ import annotations

import os
import threading
import time

import pytest

from gpcemu.core import build
from gpcemu.core.config import resolve
from gpcemu_emulator.hardware import HwSession


@pytest.mark.cores
@pytest.mark.skipif((os.cpu_count() or 1) < 2, reason="one core: threads cannot overlap")
def test_two_threads_run_two_simulations_faster_than_one_after_the_other():
    """The ratio of the two threads' wall time to the sequential one: about 1 if the loop
    held the GIL, about 0.75 on this machine's two vCPUs (0.5 on two free cores)."""
    cfg = resolve(
        flags={"sim.controller": "fixed", "scenario.name": "rocking", "scenario.duration_s": 120.0}
    )
    hw = build.hardware(cfg)
    _, sp, _ = build.scenario_signals(cfg)
    base = build.carrier_base_dps(cfg, hw, sp.size)

    def session():
        return HwSession(hw, build.controller(cfg))

    session().advance(sp, base)  # compiled and cached tables
    ratios = []
    for _ in range(5):
        a, b = session(), session()
        t0 = time.perf_counter()
        a.advance(sp, base)
        b.advance(sp, base)
        t_seq = time.perf_counter() - t0
        a, b = session(), session()
        threads = [threading.Thread(target=s.advance, args=(sp, base)) for s in (a, b)]
        t0 = time.perf_counter()
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        ratios.append((time.perf_counter() - t0) / t_seq)
    assert min(ratios) < 0.9, ratios
