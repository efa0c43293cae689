"""Bad campaign options: one line naming the option and what is allowed, exit 2, nothing
written (no folder, no journal, no lock)."""

from __future__ import annotations

import pytest

from gpcemu_testing import run_cli


@pytest.mark.parametrize(
    "args, words",
    [
        (["--sampler", "foo", "--sample", "controller.lam=0:1", "--samples", "3"], "--sampler"),
        (["--samples", "3"], "--samples needs at least one --sample"),
        (["--seeds", "20000"], "--seeds 20000 (allowed: 0 to 10000)"),
        (["--workers", "-1"], "--workers -1"),
        (["--workers", "2", "--scheduler", "tcp://127.0.0.1:8786"], "one of them"),
        (["--batch", "0"], "--batch 0"),
        (
            ["--scheduler", "bogus"],
            "--scheduler 'bogus' (allowed: tcp://HOST:PORT or tls://HOST:PORT)",
        ),
        (["--resume", "--fresh"], "--resume with --fresh"),
        (["--sweep", "/nonexistent.toml"], "sweep file '/nonexistent.toml' not found"),
        (["--grid", "controller.alpha=0.5:0.9:x"], "KEY=start:stop:num"),
    ],
)
def test_bad_sweep_options(tmp_path, args, words):
    res = run_cli("sweep", "--grid", "controller.p=4,5", *args, "--out", str(tmp_path / "s"))
    assert res.returncode == 2 and words in res.stderr, res.stderr
    assert res.stderr.count("\n") == 1 and list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    "args, words",
    [
        (["--aggregate", "max"], "--aggregate max (allowed: worst, mean)"),
        (["--trials", "0"], "--trials 0"),
        (["--param", "controller.nope=0:1"], "--param 'controller.nope=0:1'"),
        (["--param", "controller.lam=0:1e-5:log"], "LO > 0 for :log"),
        (["--max-overshoot", "-1"], "--max-overshoot -1"),
    ],
)
def test_bad_tune_options(tmp_path, args, words):
    res = run_cli("tune", *args, "--out", str(tmp_path / "t"))
    assert res.returncode == 2 and words in res.stderr, res.stderr
    assert res.stderr.count("\n") == 1 and list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    "text, words",
    [
        ('[grid]\n"controller.p" = [4, 5]\n[seeds]\nn = "abc"\n', "seeds n = 'abc'"),
        ('[grid]\n"controller.p" = [4, 5]\n[seeds]\nn = 20000\n', "seeds 20000 (allowed: 0 to"),
        ('[grid]\n"controller.p" = [4, 5]\n[seeds]\nbase = -1\n', "seed -1 (allowed: 0 to"),
        ('[grid]\n"controller.p" = [4, 5]\n[seeds]\nn = 2.5\n', "seeds n = 2.5"),
        ('[grid]\n"controller.p" = [4, 5]\n[seeds]\nbase = true\n', "seeds base = True"),
        ('seeds = 3\n[grid]\n"controller.p" = [4, 5]\n', "seeds (allowed: a table"),
        ('[samples]\nn = "x"\n"controller.lam" = [0, 1]\n', "samples n = 'x'"),
        ('[samples]\nn = 3\nmethod = 4\n"controller.lam" = [0, 1]\n', "samples method"),
    ],
)
def test_bad_sweep_files(tmp_path, text, words):
    """A sweep file's counts and seeds are held to the ranges of the options they mirror."""
    f = tmp_path / "s.toml"
    f.write_text(text)
    res = run_cli("sweep", "--sweep", str(f), "--out", str(tmp_path / "s"))
    assert res.returncode == 2 and words in res.stderr, res.stderr
    assert res.stderr.count("\n") == 1 and sorted(p.name for p in tmp_path.iterdir()) == ["s.toml"]
