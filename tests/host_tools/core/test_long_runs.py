"""Runs of any length in bounded memory: chunked runs give the traces of one call, and the
metrics accumulated chunk by chunk equal those computed from the full traces."""

from __future__ import annotations

import numpy as np
import pytest

from gpcemu.core.config import resolve
from gpcemu.core.simulate import TRACE_NAMES, simulate

CASES = [
    ("rocking", ["gyro.arw_deg_rth=0.05", "pwm.dead_band_ticks=100"], 12.0),
    ("step", [], 3.0),
    ("square", ["gyro.arw_deg_rth=0.05"], 9.0),
    ("step", ["scenario.step_dps=0"], 2.0),
]


@pytest.mark.parametrize("scenario,sets,dur", CASES)
def test_chunked_run_equals_the_whole_run(tmp_path, scenario, sets, dur):
    cfg = resolve(
        overrides=sets,
        flags={"scenario.name": scenario, "sim.controller": "fixed", "scenario.duration_s": dur},
    )
    whole = simulate(cfg)
    chunked = simulate(cfg, trace_dir=str(tmp_path / "tr"), chunk=777)
    assert chunked.streamed and not whole.streamed
    for name in TRACE_NAMES:  # the same numbers, bit for bit, across 777-period chunks
        got = np.asarray(chunked.traces()[name])
        assert got.size == whole.traces()[name].size > 0, name
        np.testing.assert_array_equal(got, whole.traces()[name])
    np.testing.assert_array_equal(chunked.carrier, whole.carrier)
    for k, v in whole.metrics.items():
        got = chunked.metrics[k]
        if v is None:
            assert got is None, k
        else:
            assert got == pytest.approx(v, rel=1e-9, abs=1e-12), k


def test_a_long_run_without_traces_keeps_only_its_metrics():
    cfg = resolve(
        flags={"scenario.name": "rocking", "sim.controller": "fixed", "scenario.duration_s": 700.0}
    )
    run = simulate(cfg)  # past the in-memory limit: chunked, no traces kept
    assert run.streamed and run.code.size == 0
    assert 0 < run.metrics["rate_amplitude_dps"] < 0.05 and run.metrics["overflows"] == 0
