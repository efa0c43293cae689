"""The HDL bundle's self-checking testbench fails when it saw less than it should, in
Icarus and in Verilator: it knows the ticks and every stimulus, gate and compare event it
must see (``tb_vectors_expect.vh``). Generated over the ways the files can lose or gain
evidence; and ``gpcemu hdl`` refuses what its tools could not run."""

from __future__ import annotations

import shutil
import subprocess

import pytest

from gpcemu.core.config import resolve
from gpcemu.fpga.bundle import write_bundle
from gpcemu_testing import run_cli
from gpcemu_testing.cases import CLEAN_ENV, VECTOR_CONFIGS, make_in, needs_sims

pytestmark = pytest.mark.toolchain


def _cut(name: str, keep):
    def f(d):
        lines = (d / name).read_text().splitlines(keepends=True)
        (d / name).write_text("".join(keep(lines)))

    return f


DAMAGE = {
    "empty stimulus": _cut("stimulus.txt", lambda x: []),
    "a tick count of 0": _cut("stimulus.txt", lambda x: ["0\n", *x[1:]]),
    "the stimulus without its last half": _cut("stimulus.txt", lambda x: x[: len(x) // 2]),
    "no expected gate edges": _cut("expected_gates.txt", lambda x: []),
    "the last compare load dropped": _cut("expected_loads.txt", lambda x: x[:-1]),
    "the last gate edge dropped": _cut("expected_gates.txt", lambda x: x[:-1]),
    "a missing file": lambda d: (d / "expected_loads.txt").unlink(),
}


RUN = {"icarus": ["vvp", "-n", "tb_vectors.vvp"], "verilator": ["./obj_dir/tb_vectors"]}
"""The testbench built once per simulator, run in a damaged copy of its folder."""


@pytest.fixture(scope="module")
def hdl_bundle(tmp_path_factory):
    d = tmp_path_factory.mktemp("hdl-evidence") / "hdl"
    write_bundle(resolve(overrides=VECTOR_CONFIGS["bipolar-zero"]), str(d), 300, 3)
    r = make_in(d, "test-vectors")  # builds both, and the whole files pass
    assert r.returncode == 0 and r.stdout.count("PASS: ") == 2, r.stdout[-2000:]
    return d


@needs_sims
@pytest.mark.parametrize("sim", list(RUN))
@pytest.mark.parametrize("damage", list(DAMAGE))
def test_the_testbench_fails_on_missing_evidence(hdl_bundle, tmp_path, damage, sim):
    d = tmp_path / "hdl"
    shutil.copytree(hdl_bundle, d)
    DAMAGE[damage](d)
    r = subprocess.run(RUN[sim], cwd=d, env=CLEAN_ENV, capture_output=True, text=True)
    assert r.returncode != 0 and "FAIL" in r.stdout and "PASS" not in r.stdout, (
        damage,
        r.stdout[-2000:],
    )


@pytest.mark.parametrize(
    "args, says",
    [
        (["--periods", "99"], "--periods 99"),
        (["--periods", "10000000"], "32-bit tick count"),
    ],
)
def test_hdl_refuses_what_its_testbench_cannot_count(tmp_path, args, says):
    r = run_cli("hdl", *args, "--out", str(tmp_path / "h"))
    assert r.returncode == 2 and says in r.stderr, r.stderr
    assert not (tmp_path / "h").exists()


def test_hdl_refuses_a_path_its_tools_cannot_build_in(tmp_path):
    r = run_cli("hdl", "--periods", "100", "--out", str(tmp_path / "my bundle"))
    assert r.returncode == 2 and "cannot build in" in r.stderr, r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and not (tmp_path / "my bundle").exists()
