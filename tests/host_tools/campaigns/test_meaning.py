"""Campaigns mean what was asked: a key swept twice in any spelling, a grid on the key the
seeds own, a robustness condition on a searched key, a parameter the tuner cannot search,
a sweep file whose values are not of their declared type: each refused in one line
(exit 2, nothing written); a signed objective is minimised by its magnitude; a base
objective of zero is a table, not a crash."""

from __future__ import annotations

import json
import math

import pytest

from gpcemu_testing import run_cli

SHORT = ["--workers", "0", "--duration", "0.05", "--no-progress"]

SWEEP_FILES = {
    "a key in two spellings": '[grid]\n"plant.inertia_factor" = [0.5, 1]\n'
    "[grid.plant]\ninertia_factor = [2, 3, 4]\n",
    "a start that is text": '[grid]\n"plant.inertia_factor" = {start = "a", stop = 2, num = 3}\n',
    "a num that is a float": '[grid]\n"plant.inertia_factor" = {start = 1, stop = 2, num = 3.0}\n',
    "an infinite start": '[grid]\n"plant.inertia_factor" = {start = inf, stop = 2, num = 3}\n',
    "a grid that is a number": "grid = 5\n",
    "samples that are a number": "samples = 5\n",
    "a sampled key in two spellings": '[samples]\nn = 4\n"controller.alpha" = [0.6, 0.8]\n'
    "[samples.controller]\nalpha = [0.5, 0.7]\n",
}


@pytest.mark.parametrize("name", list(SWEEP_FILES))
def test_a_sweep_file_that_means_two_things_is_refused(tmp_path, name):
    f = tmp_path / "s.toml"
    f.write_text(SWEEP_FILES[name])
    r = run_cli("sweep", "--sweep", str(f), *SHORT, "--out", str(tmp_path / "o"))
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1, (name, r.stderr)
    assert "internal error" not in r.stderr and not (tmp_path / "o").exists()


def test_a_grid_on_the_seed_with_derived_seeds_is_refused(tmp_path):
    r = run_cli("sweep", "--grid", "gyro.seed=11,22", "--seeds", "2", *SHORT,
                "--out", str(tmp_path / "o"))  # fmt: skip
    assert r.returncode == 2 and "gyro.seed" in r.stderr, r.stderr


@pytest.mark.parametrize(
    "args, says",
    [
        (["--robust", "controller.alpha=0.1,0.9"], "searched parameter"),
        (["--param", "gyro.damping=0.1:0.9"], "controller.* key"),
        (["--param", "plant.inertia_factor=0.5:2"], "controller.* key"),
    ],
)
def test_tune_refuses_what_it_cannot_mean(tmp_path, args, says):
    r = run_cli("tune", *args, "--trials", "2", *SHORT, "--out", str(tmp_path / "o"))
    assert r.returncode == 2 and says in r.stderr, r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and not (tmp_path / "o").exists()


def test_a_zero_base_objective_and_a_signed_one(tmp_path):
    zero = run_cli("tune", "--objective", "saturations", "--trials", "3", *SHORT, "--json",
                   "--out", str(tmp_path / "z"))  # fmt: skip
    assert zero.returncode in (0, 1) and "internal error" not in zero.stderr, zero.stderr
    info = json.loads(zero.stdout)
    assert info["base"]["objective"] == 0 and info["ratio"] is None
    signed = run_cli("tune", "--objective", "steady_state_error_dps", "--trials", "3", *SHORT,
                     "--json", "--out", str(tmp_path / "s"))  # fmt: skip
    assert signed.returncode in (0, 1) and "internal error" not in signed.stderr, signed.stderr
    info = json.loads(signed.stdout)
    assert info["best"]["objective"] >= 0 and math.isfinite(info["best"]["objective"])
