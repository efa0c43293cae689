"""``--controller float32`` through the commands: simulate, its refusals, the campaigns."""

from __future__ import annotations

import json
import subprocess

import pytest

from gpcemu.campaigns.table import read_table


def test_simulate_runs_the_single_precision_firmware(cli):
    r = cli("simulate", "--controller", "float32", "--json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["config"]["sim"]["controller"] == "float32"
    assert 0.0 < out["metrics"]["overshoot_pct"] < 5.0
    assert out["metrics"]["overflows"] is None  # no Q-format words to saturate


def test_what_the_single_firmware_cannot_run_is_refused(cli):
    r = cli("simulate", "--controller", "float32", "--set", "scenario.duration_s=20000")
    assert r.returncode == 2 and r.stdout == ""
    assert r.stderr.count("\n") == 1 and "scenario.duration_s" in r.stderr, r.stderr
    assert "float32" in r.stderr


def test_simulate_runs_the_single_precision_constrained_step(cli):
    """Its closed loop on the paper's step with the envelope: what the float64
    reference's gives, to the printed digits of the overshoot and the settling time."""
    args = ["--set", "controller.constraints=qp", "--set", "controller.envelope=step", "--json"]
    runs = {}
    for controller in ("float32", "float"):
        r = cli("simulate", "--controller", controller, *args)
        assert r.returncode == 0, r.stderr
        runs[controller] = json.loads(r.stdout)["metrics"]
    m32, m64 = runs["float32"], runs["float"]
    assert m32["overshoot_pct"] < 2.0 and m32["qp_iterations"] == m64["qp_iterations"]
    assert m32["settling_time_2pct_ms"] == pytest.approx(m64["settling_time_2pct_ms"], abs=0.1)


def test_a_sweep_takes_the_single_firmware(cli, tmp_path):
    out = tmp_path / "s"
    r = cli(
        "sweep",
        "--controller",
        "float32",
        "--grid",
        "plant.inertia_factor=1,2",
        "--workers",
        "0",
        "--no-progress",
        "--out",
        str(out),
    )
    assert r.returncode == 0, r.stderr
    rows = read_table(str(out / "results.parquet")).to_pylist()
    assert len(rows) == 2 and all(0.0 < row["overshoot_pct"] < 50.0 for row in rows)


@pytest.mark.slow
def test_a_tune_takes_the_single_firmware(cli, tmp_path):
    out = tmp_path / "t"
    args = ["tune", "--controller", "float32", "--trials", "2", "--batch", "2"]
    r = cli(*args, "--workers", "0", "--max-overshoot", "50", "--no-progress", "--out", str(out))
    assert r.returncode == 0, r.stderr
    assert 'controller = "float32"' in (out / "best.toml").read_text()
    # the tuned TOML is a handoff's input as it is: the single-precision bundle
    d = tmp_path / "c"
    r = cli("codegen", "--config", str(out / "best.toml"), "--out", str(d))
    assert r.returncode == 0, r.stderr
    assert "GPC_FPU_FTZ" in (d / "gpc_arith.h").read_text()
    m = subprocess.run(["make", "-C", str(d), "test"], capture_output=True, text=True)
    assert m.returncode == 0 and "PASS: 9660 vectors" in m.stdout, m.stdout + m.stderr
