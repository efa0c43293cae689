"""The HDL bundle in the FPGA team's own flow: ``make test-vectors`` runs the self-checking
Verilog testbench in Icarus Verilog and in Verilator with a PATH and PYTHONPATH that do
not reach gpcemu's environment, agrees with the cocotb co-simulation's counts, and fails
in both simulators on a planted one-tick error in the RTL. No bundle file (HDL or C)
carries a path of the machine that generated it."""

from __future__ import annotations

import os
import sys

import pytest

from gpcemu.core.config import resolve
from gpcemu.fpga import cosim
from gpcemu.fpga.bundle import write_bundle
from gpcemu_testing import ROOT
from gpcemu_testing.cases import VECTOR_CONFIGS, make_in, needs_sims

pytestmark = pytest.mark.toolchain


def _bundle(tmp_path, sets, periods=2000):
    d = tmp_path / "hdl"
    write_bundle(resolve(overrides=sets), str(d), periods, 3)
    return d


@needs_sims
@pytest.mark.parametrize("name", list(VECTOR_CONFIGS))
def test_the_vectors_pass_in_both_simulators_without_gpcemu(tmp_path, name):
    d = _bundle(tmp_path, VECTOR_CONFIGS[name])
    r = make_in(d, "test-vectors")
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    passes = [x for x in r.stdout.splitlines() if x.startswith("PASS: ")]
    assert len(passes) == 2 and passes[0] == passes[1], r.stdout  # Icarus, then Verilator
    res = cosim.run(d)  # the cocotb co-simulation compares the same events
    want = (
        f"PASS: {res['gate_edges'] + res['compare_loads']} events ({res['gate_edges']} gate "
        f"edges, {res['compare_loads']} compare loads)"
    )
    assert passes[0].startswith(want) and res["mismatches"] == 0, (passes, res)


@needs_sims
@pytest.mark.parametrize("target", ["test-icarus", "test-verilator"])
def test_a_one_tick_error_in_the_rtl_fails_the_vectors(tmp_path, target):
    d = _bundle(tmp_path, VECTOR_CONFIGS["bipolar-zero"], 300)
    v = d / "gpc_pwm.v"
    good = "leg = (t >= rise && t < fall) ? HIGH : LOW;"
    assert good in v.read_text()
    v.write_text(v.read_text().replace(good, "leg = (t >= rise && t <= fall) ? HIGH : LOW;"))
    r = make_in(d, target)
    assert r.returncode != 0 and "FAIL: gates" in r.stdout, r.stdout[-2000:]


def test_no_bundle_file_names_the_generating_machine(tmp_path):
    from gpcemu.handoff.bundle import write_bundle as write_c

    cfg = resolve()
    write_bundle(cfg, str(tmp_path / "hdl"), 100, 1)
    write_c(cfg, str(tmp_path / "c"))
    here = {str(ROOT), str(tmp_path), sys.executable, str(os.path.dirname(sys.executable))}
    files = [*(tmp_path / "hdl").rglob("*"), *(tmp_path / "c").rglob("*")]
    assert any(f.parent.name == "f28335" for f in files)  # the kit's folder is looked in too
    for f in (f for f in files if f.is_file()):
        text = f.read_text(errors="replace")
        found = [p for p in here if p in text]
        assert not found, (f.name, found)
