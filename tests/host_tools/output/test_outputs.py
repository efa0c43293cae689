"""Outputs appear whole or not at all, one writer at a time; an interrupted command leaves
the previous output intact and says so in one line."""

from __future__ import annotations

import fcntl
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from gpcemu.output.folders import OutputError, output_folder
from gpcemu.output.manifest import MANIFEST
from gpcemu_testing import ROOT


def leftovers(parent) -> list[str]:
    return [p for p in os.listdir(parent) if ".new-" in p or ".old-" in p]


def test_a_failure_inside_leaves_the_previous_output(tmp_path):
    out = tmp_path / "out"
    with output_folder(out) as tmp:
        Path(tmp, "a.txt").write_text("good")
    with pytest.raises(RuntimeError), output_folder(out) as tmp:
        Path(tmp, "a.txt").write_text("half")
        raise RuntimeError("disk full")
    assert (out / "a.txt").read_text() == "good" and leftovers(tmp_path) == []


def test_a_second_writer_is_refused_while_the_first_runs(tmp_path, cli):
    out = tmp_path / "run"
    with open(tmp_path / ".run.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        r = cli("simulate", "--duration", "0.05", "--out", str(out))
    assert r.returncode == 2 and "being written by another" in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and not out.exists()


def test_an_out_that_cannot_be_written_is_refused_before_the_run(tmp_path, cli):
    """A folder under a regular file can be written by nobody, root included."""
    f = tmp_path / "plain_file"
    f.write_text("x")
    t0 = time.perf_counter()
    r = cli("paper", "--out", str(f / "paper"))
    assert r.returncode == 2 and "cannot be written" in r.stderr, r.stderr
    assert time.perf_counter() - t0 < 1.0  # refused before any experiment ran
    assert f.read_text() == "x"


def test_the_out_checks_refuse_a_file(tmp_path):
    f = tmp_path / "f"
    f.write_text("x")
    with pytest.raises(OutputError, match="is a file"), output_folder(f):
        pass
    assert f.read_text() == "x"


@pytest.mark.slow
@pytest.mark.parametrize("sig,code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_interrupting_a_real_process_keeps_the_previous_output(tmp_path, sig, code):
    """``gpcemu paper`` is interrupted while it runs its experiments (a real process and
    a real signal): one line, the exit code of the signal, the old report untouched, no
    temporary folder left."""
    out = tmp_path / "paper"
    with output_folder(out) as tmp:  # a previous output of gpcemu's
        Path(tmp, "report.md").write_text("the previous report")
    exe = [sys.executable, "-m", "gpcemu.cli", "paper", "--out", str(out)]
    p = subprocess.Popen(exe, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert p.stderr is not None
    for line in p.stderr:  # wait until the experiments are running
        if line.startswith("[1/"):
            break
    p.send_signal(sig)
    _, err = p.communicate(timeout=120)
    assert p.returncode == code, err
    lines = [x for x in err.strip().splitlines() if not x.startswith("[")]  # no progress
    assert lines == [
        ("gpcemu: interrupted" if sig == signal.SIGINT else "gpcemu: interrupted (terminated)")
    ]
    assert "Traceback" not in err
    assert (out / "report.md").read_text() == "the previous report"
    assert leftovers(tmp_path) == []


def _sim(cli, out, *extra):
    return cli("simulate", "--duration", "0.02", "--out", str(out), *extra)


def test_a_folder_holding_a_users_file_is_refused_and_untouched(tmp_path, cli):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "notes.txt").write_text("my notes")
    r = _sim(cli, out)
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert "did not write (notes.txt;" in r.stderr and str(out) in r.stderr
    assert sorted(os.listdir(out)) == ["notes.txt"]
    assert (out / "notes.txt").read_text() == "my notes"


def test_a_folder_gpcemu_wrote_is_replaced_and_an_empty_one_taken(tmp_path, cli):
    out = tmp_path / "run"
    out.mkdir()  # empty: taken
    assert _sim(cli, out).returncode == 0
    first = json.loads((out / MANIFEST).read_text())
    assert first["command"].startswith("gpcemu simulate") and "plot.png" in first["files"]
    assert set(first["files"]) == {
        str(p.relative_to(out)) for p in out.rglob("*") if p.is_file() and p.name != MANIFEST
    }
    (out / "plot.png").unlink()  # what gpcemu wrote, changed: still gpcemu's
    assert _sim(cli, out).returncode == 0 and (out / "plot.png").exists()
    (out / "traces" / "mine.npy").write_text("x")  # a user's file inside: refused
    r = _sim(cli, out)
    assert r.returncode == 2 and "traces/mine.npy" in r.stderr
    assert (out / "traces" / "mine.npy").read_text() == "x"


def test_a_path_through_dotdot_is_judged_where_it_leads(tmp_path, cli):
    parent = tmp_path / "parent"
    (parent / "sub").mkdir(parents=True)
    (parent / "thesis.tex").write_text("years of work")
    r = _sim(cli, f"{parent}/sub/..")
    assert r.returncode == 2 and "thesis.tex" in r.stderr, r.stderr
    assert sorted(os.listdir(parent)) == ["sub", "thesis.tex"]


def test_a_symbolic_link_is_judged_by_its_target(tmp_path, cli):
    users = tmp_path / "users"
    users.mkdir()
    (users / "data.csv").write_text("1,2")
    link = tmp_path / "link"
    link.symlink_to(users)
    r = _sim(cli, link)
    assert r.returncode == 2 and "data.csv" in r.stderr and (users / "data.csv").exists()
    ours = tmp_path / "ours"
    assert _sim(cli, ours).returncode == 0
    link2 = tmp_path / "link2"
    link2.symlink_to(ours)
    assert _sim(cli, link2).returncode == 0
    assert link2.is_symlink() and (ours / MANIFEST).exists()


@pytest.mark.parametrize(
    "args",
    [
        ["simulate", "--duration", "0.03", "--vcd", "{f}/w.vcd"],
        ["simulate", "--duration", "0.03", "--vcd", "/proc/gpcemu.vcd"],
        ["codegen", "--out", "{f}/bundle"],
        ["codegen", "--out", "/proc/gpcemu-bundle"],
        ["hdl", "--periods", "10", "--out", "/proc/gpcemu-hdl"],
        ["sweep", "--grid", "controller.p=4,5", "--workers", "0", "--out", "{f}/s"],
        ["sweep", "--grid", "controller.p=4,5", "--workers", "0", "--out", "/proc/gpcemu-s"],
        ["tune", "--trials", "2", "--out", "/proc/gpcemu-t"],
    ],
)
def test_unwritable_paths_are_one_line(tmp_path, cli, args):
    f = tmp_path / "plain_file"
    f.write_text("x")
    r = cli(*[a.format(f=f) for a in args])
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert "gpcemu: error:" in r.stderr and "Traceback" not in r.stderr
    assert sorted(os.listdir(tmp_path)) == ["plain_file"]


def test_a_killed_writers_temporary_is_removed_by_the_next_writer(tmp_path):
    """A real process is SIGKILLed while it writes ``--out``: its temporary stays (nothing
    runs after SIGKILL); the next command on the same folder removes it."""
    out = tmp_path / "run"
    exe = [sys.executable, "-m", "gpcemu.cli", "simulate", "--duration", "600"]
    p = subprocess.Popen([*exe, "--out", str(out)], cwd=ROOT, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 120
    while not leftovers(tmp_path) and time.monotonic() < deadline:
        time.sleep(0.05)
    p.kill()
    p.wait()
    assert leftovers(tmp_path), "the writer was killed before it made its temporary"
    from gpcemu_testing import run_cli

    assert _sim(run_cli, out).returncode == 0
    assert leftovers(tmp_path) == [] and (out / MANIFEST).exists()
