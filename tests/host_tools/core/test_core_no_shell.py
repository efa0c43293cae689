"""A simulation never shells out: the cost-model latency comes from the step's operation
counts per shape, which the instrumented C confirms, and no compiler runs on the way."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from gpcemu.core import derived
from gpcemu.core.config import resolve
from gpcemu.core.design import dsp_cost
from gpcemu.core.hardware_rules import design_shape, latency_s
from gpcemu.output.errors import ConfigError
from gpcemu_testing import ROOT
from gpcemu_testing.cases import SHAPED_CONFIGS
from gpcemu_testing.designs import q_words


def gpcemu_without_compiler(tmp_path, *args: str) -> tuple[subprocess.CompletedProcess, Path]:
    """Run ``gpcemu ARGS`` with ``dsp.latency_source = "cost_model"`` in a process whose
    PATH reaches the Python and nothing else (no gcc for it or its Dask workers) and
    whose temporary folder is a fresh one: the process and that folder."""
    bindir = tmp_path / "bin"
    bindir.mkdir()
    os.symlink(sys.executable, bindir / "python3")
    scratch = tmp_path / "tmp"
    scratch.mkdir()
    env = dict(os.environ, PATH=str(bindir), TMPDIR=str(scratch), PYTHONPATH=str(ROOT))
    cmd = [sys.executable, "-m", "gpcemu.cli", *args]
    cmd += ["--controller", "fixed", "--duration", "0.05", "--json"]
    cmd += ["--set", "dsp.latency_source='cost_model'"]
    p = subprocess.run(cmd, capture_output=True, text=True, env=env, cwd=tmp_path, timeout=600)
    return p, scratch


@pytest.mark.parametrize("preset, sets", SHAPED_CONFIGS)
def test_operation_counts_per_shape_are_those_of_the_instrumented_c(preset, sets):
    from gpcemu.handoff.cycles import count_ops

    cfg = resolve(preset, overrides=sets)
    z = np.zeros(4, dtype=np.int32)
    assert count_ops(q_words(cfg), z, z) == dsp_cost.step_op_counts(*design_shape(cfg))


def test_the_latency_used_is_the_cost_models_and_the_cross_key_rule_checks_it():
    cfg = resolve(overrides=["dsp.latency_source='cost_model'"])
    lat = latency_s(cfg)
    assert lat == dsp_cost.write_latency_s(*design_shape(cfg))
    assert 1e-6 < lat < 20e-6  # the step's few hundred cycles, not the given 20 us
    # the rule checks the latency used: an offset that leaves room for the given 20 us
    # but not for the cost model's would pass with "given"; the reverse is refused
    off = 1e6 * 1e-3 - lat * 1e6 + 1.0  # just too late for the cost model's latency
    with pytest.raises(ConfigError, match="latency used"):
        derived.check(
            resolve(
                overrides=[
                    "dsp.latency_source='cost_model'",
                    f"gyro.sample_offset_us={off}",
                    "dsp.latency_us=0",
                ]
            )
        )
    resolve(overrides=[f"gyro.sample_offset_us={off - 2.0}", "dsp.latency_us=0"])


def test_a_cost_model_simulation_runs_without_a_compiler_and_leaves_no_temporary(tmp_path):
    p, scratch = gpcemu_without_compiler(tmp_path, "simulate")
    assert p.returncode == 0, p.stderr
    assert list(scratch.iterdir()) == []


@pytest.mark.slow
def test_a_cost_model_sweep_runs_on_workers_without_a_compiler(tmp_path):
    grid = ("--grid", "controller.p=4,6", "--workers", "1", "--no-progress")
    p, scratch = gpcemu_without_compiler(tmp_path, "sweep", *grid, "--out", str(tmp_path / "s"))
    assert p.returncode == 0, p.stderr
    counts = json.loads(p.stdout)["counts"]
    assert counts["failed"] == 0 and counts["ok"] + counts["saturated"] == 2, counts
    # Dask's workers keep their scratch space there; no build of the C does
    assert not [x for x in scratch.iterdir() if x.name.startswith("gpcemu-")]
