"""The output layer judged by content, at the moment of replacing: what a hostile or
careless neighbour puts beside or inside an output never loses a byte of theirs.

Generated over the class, not the cases: every companion a command opens (the lock, the
sweep's and the tune's journal) against every kind of entry that is not its own file (a
link to a user's file, a dangling link, a FIFO, a folder); every way a folder's content
can stop being gpcemu's (a file added, one changed, added while the command runs); every
glob metacharacter in a target's name against a neighbour's temporaries."""

from __future__ import annotations

import contextlib
import os
import resource
import signal
import time
from pathlib import Path

import pytest

from gpcemu.campaigns.sweep import journal_path as sweep_journal
from gpcemu.campaigns.tune import journal_path as tune_journal
from gpcemu.output.folders import OutputError, output_folder
from gpcemu_testing import run_cli

SIM = ["simulate", "--duration", "0.05"]
SWEEP = ["sweep", "--grid", "controller.p=4,5", "--workers", "0", "--duration", "0.05",
         "--no-progress"]  # fmt: skip
TUNE = ["tune", "--trials", "2", "--workers", "0", "--duration", "0.05", "--no-progress"]


def _hostile(path: Path, kind: str, victim: Path) -> None:
    if kind == "link to a user's file":
        os.symlink(victim, path)
    elif kind == "dangling link":
        os.symlink(victim.parent / "nowhere" / "x", path)
    elif kind == "fifo":
        os.mkfifo(path)
    elif kind == "folder":
        path.mkdir()


KINDS = ("link to a user's file", "dangling link", "fifo", "folder")
COMPANIONS = [
    ("lock", SIM, lambda out: Path(out).parent / f".{Path(out).name}.lock"),
    ("sweep journal", SWEEP, lambda out: Path(sweep_journal(out))),
    ("tune journal", TUNE, lambda out: Path(tune_journal(out))),
]


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("name,args,where", COMPANIONS, ids=[c[0] for c in COMPANIONS])
@pytest.mark.parametrize("resume", [False, True], ids=["new", "resume"])
def test_a_companion_that_is_not_a_regular_file_is_refused(
    tmp_path, kind, name, args, where, resume
):
    if name == "lock" and resume:
        pytest.skip("a lock has no --resume")
    victim = tmp_path / "precious.txt"
    victim.write_text("the user's data")
    out = str(tmp_path / "run")
    _hostile(where(out), kind, victim)
    extra = ["--resume"] if resume else []
    r = run_cli(*args, *extra, "--out", out)
    assert r.returncode == 2, (kind, name, r.stderr)
    assert len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert str(where(out)) in r.stderr, r.stderr
    assert victim.read_text() == "the user's data"
    assert not (tmp_path / "nowhere").exists()
    assert not Path(out).exists()


@pytest.mark.parametrize("kind", KINDS)
def test_fresh_refuses_to_discard_what_is_not_a_journal(tmp_path, kind):
    victim = tmp_path / "precious.txt"
    victim.write_text("the user's data")
    out = str(tmp_path / "run")
    _hostile(Path(sweep_journal(out)), kind, victim)
    r = run_cli(*SWEEP, "--fresh", "--out", out)
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert os.path.lexists(sweep_journal(out)) and victim.read_text() == "the user's data"


def _owned(out: Path) -> None:
    with output_folder(out) as tmp:
        Path(tmp, "report.md").write_text("gpcemu's report\n")
        Path(tmp, "sub").mkdir()
        Path(tmp, "sub", "data.txt").write_text("gpcemu's data\n")


def _append_note(o: Path) -> None:
    with open(o / "report.md", "a") as fh:
        fh.write("my note")


def _relink(o: Path) -> None:
    os.remove(o / "report.md")
    os.symlink("/etc/hostname", o / "report.md")


CHANGES = {
    "a note appended to a file gpcemu wrote": _append_note,
    "a file of the same size, other bytes": lambda o: (o / "report.md").write_text(
        "GPCEMU's report\n"
    ),
    "a file added": lambda o: (o / "mine.txt").write_text("mine"),
    "a file added in a sub-folder": lambda o: (o / "sub" / "mine.txt").write_text("mine"),
    "a file replaced by a link": _relink,
}


@pytest.mark.parametrize("change", CHANGES, ids=list(CHANGES))
@pytest.mark.parametrize("when", ["before", "during"])
def test_a_folder_changed_by_its_user_is_theirs(tmp_path, change, when):
    """Before the command (refused at the start; an edit that keeps the size, at the swap,
    where content is read) or while it runs (refused at the swap): either way the folder
    is left exactly as the user left it."""
    out = tmp_path / "out"
    _owned(out)
    if when == "before":
        CHANGES[change](out)
    snapshot = {p: p.read_bytes() for p in out.rglob("*") if p.is_file() and not p.is_symlink()}
    with pytest.raises(OutputError, match="did not write") as exc, output_folder(out) as tmp:
        Path(tmp, "report.md").write_text("the new report")
        if when == "during":
            CHANGES[change](out)
            snapshot = {
                p: p.read_bytes() for p in out.rglob("*") if p.is_file() and not p.is_symlink()
            }
    assert len(str(exc.value).splitlines()) == 1
    assert {p: p.read_bytes() for p in snapshot} == snapshot
    assert [p for p in os.listdir(tmp_path) if ".new-" in p or ".old-" in p] == []


def test_an_unchanged_folder_is_replaced(tmp_path):
    out = tmp_path / "out"
    _owned(out)
    _owned(out)  # the same content again: gpcemu's own
    with output_folder(out) as tmp:
        Path(tmp, "x").write_text("new")
    assert sorted(os.listdir(out)) == [".gpcemu-manifest.json", "x"]


@pytest.mark.parametrize("name", ["run[1]", "run*", "run?", "[r]un1", "ru[!x]1", "run1]"])
def test_a_name_is_never_a_pattern(tmp_path, name):
    """A neighbour's temporaries (``run1``'s, as a concurrent command leaves them while it
    runs) survive a command whose target's name would match them as a glob."""
    neighbour = [tmp_path / ".run1.new-0123abcd", tmp_path / ".run1.old-4567cdef"]
    for p in neighbour:
        p.mkdir()
        (p / "half.npy").write_text("a running command's output")
    stale = tmp_path / f".{name}.new-89abcdef"  # this target's own leftover: removed
    stale.mkdir()
    with output_folder(tmp_path / name) as tmp:
        Path(tmp, "a").write_text("x")
    assert all((p / "half.npy").exists() for p in neighbour)
    assert not stale.exists()


def test_a_vcd_inside_its_own_out_is_part_of_the_folder(tmp_path):
    out = tmp_path / "run"
    args = ["simulate", "--controller", "fixed", "--duration", "0.03", "--out", str(out)]
    vcd = ["--vcd", str(out / "w.vcd"), "--vcd-window", "0.02:0.0201"]
    first = run_cli(*args, *vcd)
    assert first.returncode == 0, first.stderr
    assert (out / "w.vcd").stat().st_size > 0
    again = run_cli(*args, *vcd)  # its own file: replaced, not "did not write"
    assert again.returncode == 0, again.stderr
    clash = run_cli(*args, "--vcd", str(out / "plot.png"), "--vcd-window", "0.02:0.0201")
    assert clash.returncode == 2 and "plot.png" in clash.stderr, clash.stderr


@pytest.mark.parametrize(
    "args",
    [["simulate", "--duration", "0.05"], ["codegen"], ["hdl", "--periods", "100"], SWEEP],
    ids=["simulate", "codegen", "hdl", "sweep"],
)
def test_a_name_too_long_for_its_companions_is_refused_before_the_work(tmp_path, args):
    out = tmp_path / ("n" * 241)
    r = run_cli(*args, "--out", str(out))
    assert r.returncode == 2 and "bytes long" in r.stderr, r.stderr
    assert len(r.stderr.strip().splitlines()) == 1
    assert os.listdir(tmp_path) == []
    if args[0] == "simulate":  # the longest name allowed is written, companions and all
        assert run_cli(*args, "--out", str(tmp_path / ("n" * 240))).returncode == 0


@contextlib.contextmanager
def _file_size_limit(nbytes: int):
    """Writes beyond ``nbytes`` fail with EFBIG, as a full disk fails them (ENOSPC)."""
    old = resource.getrlimit(resource.RLIMIT_FSIZE)
    prev = signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
    resource.setrlimit(resource.RLIMIT_FSIZE, (nbytes, old[1]))
    try:
        yield
    finally:
        resource.setrlimit(resource.RLIMIT_FSIZE, old)
        signal.signal(signal.SIGXFSZ, prev)


@pytest.mark.parametrize(
    "args",
    [["simulate", "--duration", "0.05"], ["codegen"], ["hdl", "--periods", "100"], SWEEP, TUNE],
    ids=["simulate", "codegen", "hdl", "sweep", "tune"],
)
def test_a_full_disk_is_one_line_and_the_previous_output_is_kept(tmp_path, args):
    out = tmp_path / "out"
    _owned(out)
    before = (out / "report.md").read_text()
    with _file_size_limit(4096):
        r = run_cli(*args, "--out", str(out))
    assert r.returncode == 2, r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and "too large" in r.stderr, r.stderr
    assert (out / "report.md").read_text() == before
    assert [p for p in os.listdir(tmp_path) if ".new-" in p or ".old-" in p] == []


@pytest.mark.parametrize("path", ["/dev/full", "/dev/null"])
def test_a_vcd_at_a_device_is_refused(tmp_path, path):
    r = run_cli("simulate", "--controller", "fixed", "--duration", "0.03", "--vcd", path)
    assert r.returncode == 2 and "not a regular file" in r.stderr, r.stderr
    assert os.path.exists(path) and not Path(path).is_file()


@pytest.mark.parametrize("opt", ["--out", "--vcd"])
def test_an_empty_path_is_refused(opt):
    r = run_cli("simulate", "--duration", "0.05", opt, "")
    assert r.returncode == 2 and "is empty" in r.stderr, r.stderr


EVERY_OUT = {
    "simulate": ["simulate", "--duration", "0.05"],
    "paper": ["paper"],
    "bench": ["bench", "--no-targets", "--campaign-runs", "0", "--repeats", "1"],
    "codegen": ["codegen"],
    "hdl": ["hdl", "--periods", "100"],
    "sweep": SWEEP,
    "tune": TUNE,
}


@pytest.mark.parametrize("where", ["/proc/gpcemu-out", "/sys/gpcemu-out"])
@pytest.mark.parametrize("command", list(EVERY_OUT))
def test_a_folder_nobody_can_write_is_refused_before_the_work(command, where):
    """Root's permission bits say yes to /proc and /sys; making a folder there says no."""
    t0 = time.perf_counter()
    r = run_cli(*EVERY_OUT[command], "--out", where)
    assert r.returncode == 2 and "cannot be written" in r.stderr, r.stderr
    assert len(r.stderr.strip().splitlines()) == 1
    assert time.perf_counter() - t0 < 5.0  # before the work (bench: a minute of it)


@pytest.mark.processes
def test_a_full_disk_under_numbas_cache_is_one_line(tmp_path):
    """A cold kernel cache (a fresh NUMBA_CACHE_DIR) written on a full disk: the write
    that fails is Numba's, outside the command's outputs; still one line, exit 2."""
    import subprocess
    import sys

    from gpcemu_testing import ROOT

    def limit():
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        resource.setrlimit(resource.RLIMIT_FSIZE, (4096, resource.RLIM_INFINITY))

    (tmp_path / "cache").mkdir()
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "cache")}
    r = subprocess.run(
        [sys.executable, "-m", "gpcemu.cli", "simulate", "--controller", "fixed",
         "--duration", "0.05", "--json"],
        cwd=ROOT, env=env, capture_output=True, text=True, preexec_fn=limit, timeout=600,
    )  # fmt: skip
    assert r.returncode == 2, r.stderr[-2000:]
    assert len(r.stderr.strip().splitlines()) == 1 and "too large" in r.stderr, r.stderr
