"""The FPGA handoff in the real tools: Icarus + cocotb co-simulation against the emulator's
block model, a planted late load caught, Verilator lint, Yosys synthesis."""

from __future__ import annotations

import json

import pytest

from gpcemu.core.config import resolve
from gpcemu.fpga import cosim
from gpcemu.fpga.bundle import write_bundle
from gpcemu.fpga.hdl import generate
from gpcemu.fpga.tools import lint, missing_tools, synth
from gpcemu_testing.cases import HDL_CONFIGS

pytestmark = pytest.mark.toolchain

MISSING = missing_tools()
needs_hdl = pytest.mark.skipif(
    bool(MISSING), reason=f"HDL tools not installed ({', '.join(MISSING)}): make setup-tools"
)


def bundle(tmp_path, sets, periods, seed=1):
    d = tmp_path / "hdl"
    write_bundle(resolve(overrides=sets), str(d), periods, seed)
    return d


@needs_hdl
@pytest.mark.slow
@pytest.mark.parametrize("name", list(HDL_CONFIGS))
def test_cosimulation_matches_the_emulator_tick_for_tick(tmp_path, name):
    res = cosim.run(bundle(tmp_path, HDL_CONFIGS[name], 10_000))
    assert res["periods"] == 10_000 and res["gate_edges"] > 10_000
    assert res["writes"] > 10_000 and res["resets"] >= 10 and res["compare_loads"] > 1000
    assert res["mismatches"] == 0, res


@needs_hdl
def test_a_load_one_tick_late_is_caught(tmp_path):
    d = bundle(tmp_path, HDL_CONFIGS["unipolar-zero_period-db3"], 2000)
    v = d / "gpc_pwm.v"
    good = "(tau_n == 0 || (`GPC_PWM_LOAD_ZP && tau_n == TB))"
    assert good in v.read_text()
    v.write_text(v.read_text().replace(good, "(tau == 0 || (`GPC_PWM_LOAD_ZP && tau == TB))"))
    res = cosim.run(d)
    assert res["mismatches"] > 0 and res["first_mismatch_tick"] is not None


@needs_hdl
def test_rtl_waveform_is_written(tmp_path):
    d = bundle(tmp_path, HDL_CONFIGS["bipolar-zero"], 200)
    res = cosim.run(d, dump=True)
    assert res["mismatches"] == 0
    text = (d / "rtl.vcd").read_text()
    assert "$timescale" in text and " a_hi " in text and " cmp_active " in text


@needs_hdl
def test_lint_clean_and_synthesis_counts(tmp_path):
    d = bundle(tmp_path, [], 100)
    assert lint(d) == []
    res = synth(d)
    for target in ("generic_lut4", "ice40"):
        # 3 x 13-bit compares + 13-bit phase + 4 gates + pending: at least 57 flip-flops
        assert res[target]["flip_flops"] >= 57 and res[target]["luts"] > 0
    assert res["ice40"]["carry"] > 0


def test_generation_is_deterministic_and_refuses_nothing_silently(tmp_path):
    a = generate(resolve(), 10_000, 1)
    assert a == generate(resolve(), 10_000, 1)
    h = a["gpc_pwm_params.vh"]
    assert "`define GPC_PWM_TBPRD 2500" in h and "`define GPC_PWM_SHIFT 6" in h
    assert json.loads(a["cosim.json"])["exact"] is True


def test_cli_hdl_bundle_and_bad_input(cli, tmp_path):
    out = tmp_path / "b"
    r = cli("hdl", "--out", str(out), "--periods", "500", "--json")
    assert r.returncode == 0, r.stderr
    info = json.loads(r.stdout)
    assert "gpc_pwm.v" in info["files"] and (out / "Makefile").exists()
    r = cli("hdl", "--out", str(tmp_path / "c"), "--periods", "5")
    assert r.returncode == 2 and "--periods" in r.stderr and not (tmp_path / "c").exists()
    assert (info["lint"] is None) == bool(MISSING)
    if MISSING:
        pytest.skip(f"lint and synthesis need {', '.join(MISSING)} (make setup-tools)")
    assert info["lint"] == [] and info["synth"]["ice40"]["flip_flops"] > 0
