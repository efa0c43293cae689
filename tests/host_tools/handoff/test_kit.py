"""The F28335 target kit every bundle carries (``f28335/``): its files, its options, and
its one harness source run here with the host's compiler (gpcemu's host port), every
vector of every arithmetic and law checked, and the kit failing when its tables are not
``vectors.txt``: fewer vectors, an edited word, a reset lost. The AVR and Cortex-M4 runs
of the same source are in ``tests/host_tools/targets/test_targets.py``."""

from __future__ import annotations

import re
import subprocess

import pytest

from gpcemu.handoff import kit
from gpcemu.targets import common as run
from gpcemu_testing import BUNDLE_KINDS

FILES = {
    "F28335_RAM.cmd",
    "Makefile",
    "README.md",
    "gpc_kit.c",
    "gpc_kit.h",
    "gpc_kit_port.h",
    "gpc_kit_vectors.c",
    "gpc_kit_vectors.h",
    "port_f28335.c",
}


def _n_vectors(bundle) -> int:
    text = (bundle / "gpc_vectors.h").read_text()
    m = re.search(r"GPC_VECTOR_COUNT UINT32_C\((\d+)\)", text)
    assert m, text
    return int(m.group(1))


@pytest.mark.parametrize("kind", list(BUNDLE_KINDS))
def test_every_bundle_carries_the_kit_with_its_options(c_bundle, kind):
    d = c_bundle(kind) / kit.KIT_DIR
    assert {p.name for p in d.iterdir()} == FILES
    make = (d / "Makefile").read_text()
    ops = "32" if kind.startswith("float32") else "none"
    for opt in ("--fp_mode=strict", "--fp_reassoc=off", "--float_support=fpu32", "-ml"):
        assert opt in make, opt
    assert f"--float_operations_allowed={ops}" in make
    rows = re.findall(r"^    \{0x", (d / "gpc_kit_vectors.c").read_text(), re.M)
    assert len(rows) == _n_vectors(c_bundle(kind)) > 0
    port = (d / "port_f28335.c").read_text()
    assert 'SETFLG RNDF32=1' in port and "WDCR_DISABLE" in port
    assert "$" not in make.replace("$(", "").replace("$@", "")  # every template key filled


@pytest.mark.parametrize("kind", list(BUNDLE_KINDS))
def test_the_kit_passes_every_vector_on_the_host(c_bundle, tmp_path, kind):
    b = c_bundle(kind)
    res = run.run_host(b, tmp_path)
    n = _n_vectors(b)
    assert res["passed"] and res["exit_code"] == 0, res
    assert res["vectors"] == res["expected"] == n and res["table_ok"] and res["mismatches"] == 0
    c = res["cycles"]
    assert c["min"] <= c["median"] <= c["max"] and c["calls"] == n
    stride = -(-n // 1024)
    assert c["median_of"] == -(-n // stride)  # every stride-th call, at most GPC_KIT_SAMPLES


def _edit(text: str, k: int, field: int) -> str:
    """``vectors.txt`` with field ``field`` (3 the code, 4 the digest) of the k-th vector
    off by one."""
    lines = text.splitlines()
    i = [n for n, line in enumerate(lines) if line.startswith("V")][k]
    v = lines[i].split()
    v[field] = str(int(v[field], 0) + 1)
    lines[i] = " ".join(v)
    return "\n".join(lines) + "\n"


def test_the_kit_fails_on_tables_that_are_not_vectors_txt(c_bundle, tmp_path):
    b = c_bundle("fixed")
    text = (b / "vectors.txt").read_text()
    n = _n_vectors(b)
    short = run.run_host(b, tmp_path / "short", vectors=run.head_vectors(text, n - 1))
    assert not short["passed"] and short["exit_code"] == 1
    assert (short["vectors"], short["expected"], short["table_ok"]) == (n - 1, n, False)
    state = run.run_host(b, tmp_path / "state", vectors=_edit(text, 4321, 4))
    assert not state["passed"] and (state["first_mismatch"], state["what"]) == (4322, "state")
    code = run.run_host(b, tmp_path / "code", vectors=_edit(text, 17, 3))
    assert not code["passed"] and (code["first_mismatch"], code["what"]) == (18, "code")
    lost = run.run_host(b, tmp_path / "lost", vectors=text.replace("\nR\n", "\n", 1))
    assert not lost["passed"] and not lost["table_ok"] and lost["mismatches"] == 0


def test_the_first_vectors_pass_against_their_own_evidence(c_bundle, tmp_path):
    """A deliberate prefix: its evidence written for it, a reset after its last vector
    included (the first segment of the Q-format bundle is 300 vectors long)."""
    b = c_bundle("fixed")
    res = run.run_host(b, tmp_path, first=300)
    assert res["passed"] and res["vectors"] == res["expected"] == 300 and res["table_ok"]


@pytest.mark.parametrize("kind", ["fixed", "float32-qp"])
def test_the_kits_makefile_builds_every_source_with_the_stated_options(c_bundle, kind):
    """GNU make reads the kit's Makefile as TI's tools would be run (``make -n``: no
    cl2000 here); without ``C2000_CGT`` it stops with a line that names it."""
    d = c_bundle(kind) / kit.KIT_DIR
    r = subprocess.run(
        ["make", "-n", "C2000_CGT=/opt/ti/cgt"], cwd=d, capture_output=True, text=True
    )
    assert r.returncode == 0, r.stderr
    calls = [c for c in r.stdout.replace("\\\n", " ").splitlines() if "cl2000" in c]
    assert len(calls) == 3 and all(c.startswith("/opt/ti/cgt/bin/cl2000 -v28 -ml") for c in calls)
    built = " ".join(calls)
    for src in (
        "../gpc_ctrl.c",
        "gpc_kit.c",
        "gpc_kit_vectors.c",
        "port_f28335.c",
        "F28335_RAM.cmd",
    ):
        assert src in built, src
    assert all("--fp_reassoc=off" in c and "--fp_mode=strict" in c for c in calls)
    bare = subprocess.run(["make", "-n"], cwd=d, capture_output=True, text=True)
    assert bare.returncode != 0 and "C2000_CGT" in bare.stderr
