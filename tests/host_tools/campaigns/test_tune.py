"""``gpcemu tune``: the same study whatever the workers, resumable, its outputs accepted
by the other commands, and (slow) the issue's acceptance: within 200 trials a tuning whose
worst-case ITSE is at most 0.6 of ``proposed``'s, without overshoot or saturation."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from host_tools.campaigns.table import read_table
from host_tools.campaigns.tune import journal_path
from tests.conftest import ROOT, run_cli

pytestmark = pytest.mark.slow


def trials_of(out) -> list[dict]:
    rows = read_table(os.path.join(out, "trials.parquet")).to_pylist()
    return [{k: v for k, v in r.items() if k not in ("worker", "wall_s")} for r in rows]


def test_same_study_on_a_cluster_and_in_process(tmp_path):
    args = ["tune", "--trials", "12", "--batch", "4", "--max-overshoot", "20"]
    args += ["--no-progress", "--json"]
    a = run_cli(*args, "--workers", "0", "--out", str(tmp_path / "a"))
    b = run_cli(*args, "--workers", "2", "--out", str(tmp_path / "b"))
    assert a.returncode == 0 and b.returncode == 0, a.stderr + b.stderr
    assert trials_of(tmp_path / "a") == trials_of(tmp_path / "b")
    assert json.loads(b.stdout)["timing"]["workers"] == 2
    assert len(trials_of(tmp_path / "a")) == 12
    for f in ("best.toml", "history.png", "pareto.png", "report.md", "tune.json"):
        assert (tmp_path / "b" / f).stat().st_size > 0
    assert not os.path.exists(journal_path(str(tmp_path / "b")))
    report = (tmp_path / "b" / "report.md").read_text()  # proposed against tuned, per paper
    assert "| fig4 | proposed |" in report and "| rock_2deg_1hz | proposed |" in report


def test_interrupted_tune_resumes(tmp_path):
    out = str(tmp_path / "t")
    args = ["tune", "--trials", "48", "--batch", "2", "--workers", "0", "--max-overshoot", "20"]
    args += ["--config", str(ROOT / "configs" / "hardware.toml"), "--duration", "1"]
    args += ["--no-progress"]  # dead band: about 50 ms a trial, slow enough to interrupt
    exe = str(Path(sys.executable).parent / "gpcemu")
    p = subprocess.Popen(
        [exe, *args, "--out", out], start_new_session=True, stderr=subprocess.DEVNULL
    )
    jp = journal_path(out)
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and p.poll() is None:
            if os.path.exists(jp) and Path(jp).read_text().count("\n") >= 120:
                break
            time.sleep(0.01)
        os.killpg(p.pid, signal.SIGKILL)
    finally:
        p.wait(timeout=30)
    assert os.path.exists(jp) and not os.path.exists(out)
    again = run_cli(*args, "--out", out)
    assert again.returncode == 2 and "--resume" in again.stderr
    res = run_cli(*args, "--out", out, "--resume", "--json")
    assert res.returncode == 0, res.stderr
    rows = trials_of(out)
    done = [r for r in rows if r["state"] == "COMPLETE" or r["error"]]
    assert len(done) == 48 and rows[0]["number"] == 0  # the first trials were kept


def test_best_toml_is_a_config_for_simulate_and_codegen(tmp_path):
    res = run_cli(
        "tune", "--trials", "8", "--workers", "0", "--no-progress", "--out", str(tmp_path / "t")
    )
    assert res.returncode == 1 and "no trial met the constraints" in res.stderr
    best = str(tmp_path / "t" / "best.toml")
    assert "NOT FEASIBLE" in Path(best).read_text()
    sim = run_cli("simulate", "--config", best, "--json")
    assert sim.returncode == 0, sim.stderr
    gen = run_cli("codegen", "--config", best, "--out", str(tmp_path / "c"))
    assert gen.returncode == 0, gen.stderr


@pytest.mark.parametrize(
    "extra, words",
    [
        (["--objective", "itse + fast"], "--objective term 'fast'"),
        (["--param", "controller.alpha=0.9:0.5"], "LO < HI"),
        (["--param", "controller.alpha=0.8:0.9"], "leaves out the base value 0.73"),
        (["--robust", "plant.inertia_factor=0,1"], "plant.inertia_factor"),
        (["--scenarios", "step,jog"], "--scenarios 'step,jog'"),
    ],
)
def test_bad_tune_input_one_line_exit_2(tmp_path, extra, words):
    res = run_cli("tune", "--trials", "4", "--workers", "0", *extra, "--out", str(tmp_path / "t"))
    assert res.returncode == 2 and words in res.stderr, res.stderr
    assert res.stderr.count("\n") == 1 and list(tmp_path.iterdir()) == []


def test_tune_beats_proposed_by_40_percent_within_200_trials(tmp_path):
    res = run_cli(
        "tune", "--trials", "200", "--no-progress", "--json", "--out", str(tmp_path / "t")
    )
    assert res.returncode == 0, res.stderr
    info = json.loads(res.stdout)
    assert info["ratio"] <= 0.6, info["ratio"]
    for c in info["best_conditions"]:
        assert c["overshoot_pct"] <= 2.0 and c["saturations"] == 0 and c["overflows"] == 0
    assert info["base"]["params"]["controller.alpha"] == 0.73  # the yardstick is proposed
