"""``gpcemu tune``: the same study whatever the workers, resumable, its outputs accepted
by the other commands, and (slow) the issue's acceptance: within 200 trials a tuning whose
worst-case ITSE is at most 0.6 of ``proposed``'s, without overshoot or saturation."""

from __future__ import annotations

import contextlib
import json
import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from gpcemu.campaigns.table import read_table
from gpcemu.campaigns.tune import journal_path
from gpcemu_testing import run_cli

pytestmark = [pytest.mark.slow, pytest.mark.processes]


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


def test_a_tune_interrupted_at_random_instants_is_the_tune_run_through(tmp_path):
    """20 real processes, each stopped at a random instant from its start (imports
    included) by SIGTERM or SIGKILL, each resuming the last: the trials table at the end
    is the uninterrupted study's, value for value (the machine columns apart)."""
    args = ["tune", "--trials", "24", "--batch", "4", "--workers", "0", "--seed", "7"]
    args += ["--max-overshoot", "20", "--no-progress"]
    ref = run_cli(*args, "--out", str(tmp_path / "ref"))
    assert ref.returncode == 0, ref.stderr
    out = str(tmp_path / "t")
    exe = str(Path(sys.executable).parent / "gpcemu")
    rng = random.Random(20261214)
    seen = {"killed": 0, "terminated": 0, "finished": 0}
    for i in range(20):
        sig = (signal.SIGTERM, signal.SIGKILL)[i % 2]
        p = subprocess.Popen(
            [exe, *args, "--out", out, "--resume"],
            start_new_session=True,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.PIPE,
            text=True,
        )
        time.sleep(rng.uniform(0.0, 3.0))
        with contextlib.suppress(ProcessLookupError):
            os.killpg(p.pid, sig)
        _, err = p.communicate(timeout=60)
        if p.returncode == 0:
            seen["finished"] += 1
        elif sig == signal.SIGKILL:
            assert p.returncode == -signal.SIGKILL, (p.returncode, err)
            seen["killed"] += 1
        else:
            assert p.returncode == 143, (p.returncode, err)
            assert err.strip().splitlines() == ["gpcemu: interrupted (terminated)"], err
            seen["terminated"] += 1
    res = run_cli(*args, "--out", out, "--resume")
    assert res.returncode == 0, res.stderr
    print("interruptions:", seen)
    assert seen["killed"] + seen["terminated"] >= 10, seen
    assert trials_of(out) == trials_of(tmp_path / "ref")
    assert not os.path.exists(journal_path(out))


def test_a_journal_of_another_tune_or_a_plain_retry_is_refused(tmp_path):
    out = str(tmp_path / "t")
    args = ["tune", "--trials", "4", "--batch", "2", "--workers", "0", "--no-progress"]
    jp = journal_path(out)
    Path(jp).write_text('{"campaign": "another", "runs": 4}\n')
    again = run_cli(*args, "--out", out)
    assert again.returncode == 2 and "--resume" in again.stderr
    other = run_cli(*args, "--out", out, "--resume")
    assert other.returncode == 2 and "journal of another campaign" in other.stderr
    assert run_cli(*args, "--out", out, "--fresh", "--max-overshoot", "20").returncode == 0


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
