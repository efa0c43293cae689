"""The benchmarks run and report (they assert structure, never timing)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from gpcemu.core.build import carrier_base_dps, hardware, scenario_signals
from gpcemu.core.config import resolve
from gpcemu.core.plan import plan
from gpcemu.core.simulate import simulate
from gpcemu.experiments.bench import AVR_QP_VECTORS, markdown
from gpcemu.experiments.bench_steps import HORIZONS
from gpcemu.experiments.lean_loop import firmware_arrays, lean_run
from gpcemu.experiments.paper_cases import HARDWARE
from gpcemu.handoff.cycles import CostModel, budget
from gpcemu.targets.run import BUNDLES
from gpcemu_emulator.hardware import HwSession
from gpcemu_testing import BENCH_AVR_VECTORS, make_bench_args, run_make
from gpcemu_testing.designs import q_words


@pytest.fixture(scope="module")
def bench_run(tmp_path_factory):
    """The README's ``make bench``, shortened, for the module (it is the suite's heaviest
    command, and its one run of it: the README test leaves it here): its figures and its
    folder."""
    out = tmp_path_factory.mktemp("bench") / "out"
    r = run_make(make_bench_args(out))
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    return json.loads((out / "bench.json").read_text()), out, r.stdout


@pytest.mark.slow
@pytest.mark.processes
def test_bench_reports_every_figure(bench_run):
    res, out, _ = bench_run
    presets = ["conventional", "eps1.7", "proposed", "proposed-qp"]
    assert [r["preset"] for r in res["host_step"]] == presets
    for r in res["host_step"]:
        assert r["numba_ns_per_step"] > 0 and r["c_ns_per_step"] > 0
    prop = [r for r in res["dsp_cycles"] if r["preset"] == "proposed"]
    assert [r["p"] for r in prop] == list(HORIZONS)
    cyc = [r["cycles"] for r in prop]
    assert cyc == sorted(cyc) and all(0 < r["budget_pct"] < 100 for r in prop)
    for r in prop:  # the cycles are the counts times the model, plus the ISR
        step = sum(r["counts"][k] * res["cost_model"][k]["cycles"] for k in r["counts"])
        assert r["step_cycles"] == step and r["cycles"] == step + r["isr_overhead_cycles"]
    qp = {(r["p"], r["iterations"]): r for r in res["dsp_cycles"] if "iterations" in r}
    assert set(qp) == {(1, 12), (6, 12), (16, 12), (6, 4), (6, 8), (6, 20)}
    at_6 = [qp[(6, n)]["cycles"] for n in (4, 8, 12, 20)]
    assert at_6 == sorted(at_6) and qp[(1, 12)]["cycles"] < at_6[2] < qp[(16, 12)]["cycles"]
    assert all(v["source"] for v in res["cost_model"].values())
    assert {r["controller"] for r in res["emulated_loop"]} == {"fixed", "float"}
    yards = {(y["config"], y["arithmetic"]) for y in res["loop_yardstick"]}
    assert yards == {("default", a) for a in ("fixed", "float32", "float")} | {
        ("dead band (configs/hardware.toml)", "fixed")
    }
    for y in res["loop_yardstick"]:  # the lean kernel ran (and matched, or it raises)
        assert y["realtime_factor"]["lean"]["max"] > 0 < y["project_over_lean"]["median"]
    st = res["startup"]  # measured, not compared: the two processes take about as long
    assert st["wall_s"]["min"] > 0 and st["imports_s"]["min"] > 0 and st["rest_s"]["median"] >= 0
    assert set(res["setup_per_run"]) == {"controller_change", "plant_change"}
    for s in res["setup_per_run"].values():  # measured, not compared
        assert s["plan_s"]["min"] > 0
    c = res["campaign"]
    assert c["runs"] == 16 and c["workers_2"]["s_per_run"]["min"] > 0
    assert c["tls_over_plain_tcp_2_workers"]["median_of_walls"] > 0
    assert 50 < c["workers_2"]["worker_footprint_mib"] < 4 * 1024
    assert c["speedup_2_over_1"]["min_of_walls"] > 0
    md = (out / "bench.md").read_text()
    assert md == markdown(res)  # the file is the report of the figures printed
    assert "## Campaign throughput" in md and "- the plan of each run's configuration" in md
    f32 = res["float32"]  # the single-precision step: p = 1, 6, 16 and the host rows
    rows = {(r["preset"], r["p"]): r for r in f32["cycles"]}
    assert [rows[("proposed", p)]["cycles"] for p in (1, 6, 16)] == sorted(
        rows[("proposed", p)]["cycles"] for p in (1, 6, 16)
    )
    for r in f32["cycles"]:
        step = sum(r["counts"][k] * f32["cost_model"][k]["cycles"] for k in r["counts"])
        assert (
            r["step_cycles"] == step and r["float32_over_fixed"] == r["cycles"] / r["fixed_cycles"]
        )
    assert [r["preset"] for r in f32["host_step"]] == presets
    assert all(r["numba_over_c"] > 0 for r in f32["host_step"])
    assert "## The single-precision step" in md
    # host row, budget and range; float32: three horizons and a host row; the AVR's row
    avr_rows = sum(r["bundle"] == "proposed" for r in res["avr_cycles"].get("rows", []))
    assert md.count("| proposed |") == 2 * len(HORIZONS) + 1 + 4 + avr_rows
    json.dumps(res)


@pytest.mark.slow
@pytest.mark.processes
def test_make_bench_writes_json_and_markdown(bench_run):
    _, out, printed = bench_run
    md = (out / "bench.md").read_text()
    assert md.startswith("# gpcemu bench") and md in printed  # what it printed, it wrote
    assert f"wrote {out}/bench.json and {out}/bench.md" in printed
    res = json.loads((out / "bench.json").read_text())
    avr = res["avr_cycles"]  # the cycle method checked on the AVR (the suite's one run)
    if "skipped" in avr:
        pytest.skip(avr["skipped"])
    fixed_point = {n for n in BUNDLES if not n.startswith("float32")}  # no AVR FPU
    assert {r["bundle"] for r in avr["rows"]} == fixed_point
    for row in avr["rows"]:  # every vector the kit holds: the first --avr-vectors
        assert row["passed"] and row["mismatches"] == 0, row
        assert row["vectors"] == row["expected"] == BENCH_AVR_VECTORS <= AVR_QP_VECTORS, row
        assert 0.75 <= row["ratio"] <= 1.25, row  # the model within 25 % of simavr
        assert 0 < row["measured_min"] <= row["measured_median"] <= row["measured_max"], row


def test_dsp_latency_from_the_cost_model():
    cfg = resolve(overrides=["dsp.latency_source='cost_model'"])
    b = budget(q_words(cfg), np.zeros(3, np.int32), np.zeros(3, np.int32))
    m = CostModel()
    expect = (
        b["step_cycles"]
        + m.isr["entry"].cycles
        + m.isr["context_save"].cycles
        + m.isr["call"].cycles
    ) / 150e6
    assert hardware(cfg).latency_s == expect
    assert simulate(cfg).metrics["settling_time_2pct_ms"] is not None


@pytest.mark.parametrize(
    "sets, arithmetic",
    [
        ([], "fixed"),
        (HARDWARE, "fixed"),
        (HARDWARE + ["scenario.name='rocking'"], "fixed"),
        ([], "float32"),
        (HARDWARE, "float32"),
        ([], "float"),
    ],
)
def test_the_lean_kernel_gives_the_project_loops_traces(sets, arithmetic):
    """The yardstick is only one if it computes the same run: codes and readings equal,
    under each arithmetic's firmware."""
    cfg = resolve(  # no recorded window: the lean kernel records none
        "proposed",
        overrides=[*sets, "sim.carrier_trace_periods=0"],
        flags={"sim.controller": arithmetic, "scenario.duration_s": 0.5},
    )
    hw = hardware(cfg)
    _, sp, _ = scenario_signals(cfg)
    base = carrier_base_dps(cfg, hw, sp.size)
    ref = simulate(cfg)
    s = HwSession(hw, plan(cfg).controller())
    noise = s.sigma * s.rng.standard_normal(sp.size) if s.rng is not None else np.zeros(0)
    c = plan(cfg).controller()
    st, fw = firmware_arrays(c)
    assert st.dtype == {"fixed": np.int32, "float32": np.float32, "float": np.float64}[arithmetic]
    meas, code = np.zeros(sp.size), np.zeros(sp.size)
    lean_run(s.prm, s.phi, s.gam, s.tabs, st, fw, c.rate_frac, sp, base, noise, meas, code)
    assert np.array_equal(code, ref.code) and np.array_equal(meas, ref.rate_meas_dps)
    assert np.abs(code).max() > 100
