"""Fault injection: the firmware survives each fault (no 32-bit overflow, counters that
show what happened) and recovers after it ends, judged against the same run without it."""

from __future__ import annotations

import numpy as np
import pytest

from gpcemu.core.config import resolve
from gpcemu.core.simulate import simulate

BASE = ["scenario.duration_s=0.6"]
G = ["faults.gyro_start_s=0.2", "faults.gyro_end_s=0.25"]
FAULTS = {
    "dropout": ["faults.gyro='dropout'", *G],
    "stuck": ["faults.gyro='stuck'", "faults.gyro_value_dps=0.0", *G],
    "spikes": [
        "faults.gyro='spikes'",
        "faults.gyro_value_dps=50.0",
        "faults.gyro_spike_every=10",
        *G,
    ],
    "bias_step": ["faults.gyro='bias_step'", "faults.gyro_value_dps=1.0", *G],
    "saturation": ["faults.gyro='saturation'", "faults.gyro_value_dps=1.0", *G],
    "overrun": ["faults.overrun_start_s=0.005", "faults.overrun_end_s=0.03"],
    "bus_sag": [
        "faults.bus_sag_start_s=0.01",
        "faults.bus_sag_end_s=0.06",
        "faults.bus_sag_v=20.0",
    ],
}


@pytest.fixture(scope="module")
def clean():
    return simulate(resolve(overrides=BASE, flags={"sim.controller": "fixed"}))


@pytest.mark.parametrize("name", list(FAULTS))
def test_the_firmware_survives_and_recovers(clean, name):
    run = simulate(resolve(overrides=BASE + FAULTS[name], flags={"sim.controller": "fixed"}))
    m = run.metrics
    dev = np.abs(run.rate_plant_dps - clean.rate_plant_dps)
    assert dev.max() > 0.01  # the fault did something
    assert m["overflows"] == 0  # no 32-bit saturation: no corruption
    assert m["recovery_time_ms"] is not None and m["recovery_time_ms"] < 200.0
    assert dev[-100:].max() < 0.01  # back on the undisturbed trajectory
    assert np.abs(run.code).max() <= 12000
    if name in ("stuck", "saturation"):  # the clamps show the fault
        assert m["saturations"] > clean.metrics["saturations"]
    if name == "overrun":
        assert m["missed_writes"] == 25 and "missed_writes" not in clean.metrics


def test_a_dropout_holds_the_last_sample(clean):
    run = simulate(resolve(overrides=BASE + FAULTS["dropout"], flags={"sim.controller": "fixed"}))
    held = run.rate_meas_dps[200:250]
    assert np.all(held == run.rate_meas_dps[199]) and run.rate_meas_dps[250] != held[0]


def test_faults_in_a_chunked_run_equal_the_whole_run(tmp_path):
    cfg = resolve(overrides=BASE + FAULTS["spikes"], flags={"sim.controller": "fixed"})
    a, b = simulate(cfg), simulate(cfg, chunk=97, trace_dir=str(tmp_path / "traces"))
    chunked = np.load(tmp_path / "traces" / "rate_meas_dps.npy")
    assert chunked.size == a.rate_meas_dps.size > 0
    np.testing.assert_array_equal(a.rate_meas_dps, chunked)
    np.testing.assert_array_equal(a.code, np.load(tmp_path / "traces" / "code.npy"))
    assert a.metrics["recovery_time_ms"] == b.metrics["recovery_time_ms"]


def test_a_fault_window_that_ends_before_it_starts_is_refused(cli):
    r = cli(
        "simulate",
        "--set",
        "faults.gyro='stuck'",
        "--set",
        "faults.gyro_start_s=0.2",
        "--set",
        "faults.gyro_end_s=0.1",
    )
    assert r.returncode == 2 and "faults.gyro_end_s" in r.stderr
