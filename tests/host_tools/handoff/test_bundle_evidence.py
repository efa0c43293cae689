"""A bundle's own test fails when it saw less than it should: it knows how many vectors
``vectors.txt`` holds and the digest of every word of it (``gpc_vectors.h``), so a
truncated, shortened, edited, empty, header-only or unreadable file fails, in every
arithmetic and law. Generated over the ways a file can lose evidence."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import pytest

from gpcemu.handoff.digest import vector_evidence
from gpcemu_testing import BUNDLE_KINDS


def _lines(text: str) -> list[str]:
    return text.splitlines(keepends=True)


def _without_middle_vector(text: str) -> str:
    lines = _lines(text)
    vs = [i for i, x in enumerate(lines) if x.startswith("V")]
    return "".join(lines[: vs[len(vs) // 2]] + lines[vs[len(vs) // 2] + 1 :])


DAMAGE = {
    "half the file": lambda t: "".join(_lines(t)[: len(_lines(t)) // 2]),
    "the last vector cut mid-line": lambda t: t[: t.rstrip("\n").rfind(" ")],
    "the last vector dropped": lambda t: "".join(_lines(t)[:-1]),
    "a vector in the middle dropped": _without_middle_vector,
    "a reset dropped": lambda t: "".join(
        x for i, x in enumerate(_lines(t)) if not (x.startswith("R") and i > 2)
    ),
    "empty": lambda t: "",
    "the comment alone": lambda t: _lines(t)[0],
    "a stray line": lambda t: t + "X 1 2 3 4\n",
}


@pytest.fixture(scope="module")
def drivers(c_bundle, tmp_path_factory):
    """Each bundle's driver built once, with its bundle's vectors text."""
    out = {}
    for kind in BUNDLE_KINDS:
        d = tmp_path_factory.mktemp(f"drv-{kind}")
        src = c_bundle(kind)
        shutil.copytree(src, d, dirs_exist_ok=True)
        subprocess.run(["make", "-s", "-C", str(d), "gpc_test"], check=True)
        out[kind] = (d, (src / "vectors.txt").read_text())
    return out


def _replay(d: Path, path: Path) -> subprocess.CompletedProcess:
    return subprocess.run([str(d / "gpc_test"), str(path)], capture_output=True, text=True)


@pytest.mark.parametrize("kind", list(BUNDLE_KINDS))
def test_the_whole_file_passes(drivers, kind):
    d, text = drivers[kind]
    r = _replay(d, d / "vectors.txt")
    n, _ = vector_evidence(text)
    assert r.returncode == 0 and r.stdout.strip() == f"PASS: {n} vectors (codes and states)"


@pytest.mark.parametrize("damage", list(DAMAGE))
@pytest.mark.parametrize("kind", list(BUNDLE_KINDS))
def test_missing_evidence_fails(drivers, kind, damage, tmp_path):
    d, text = drivers[kind]
    bad = DAMAGE[damage](text)
    assert bad != text
    (tmp_path / "v.txt").write_text(bad)
    r = _replay(d, tmp_path / "v.txt")
    assert r.returncode != 0 and "FAIL" in r.stdout and "PASS" not in r.stdout, (damage, r.stdout)


@pytest.mark.parametrize("kind", list(BUNDLE_KINDS))
def test_a_folder_or_a_missing_file_fails(drivers, kind, tmp_path):
    d, _ = drivers[kind]
    for path in (tmp_path, tmp_path / "none.txt"):
        r = _replay(d, path)
        assert r.returncode == 2 and "FAIL" in r.stdout, r.stdout


def test_another_bundles_vectors_fail(drivers):
    """The clamp bundle's driver on the constrained bundle's file of the same design:
    every line well formed, another file."""
    d, _ = drivers["fixed"]
    r = _replay(d, drivers["fixed-qp"][0] / "vectors.txt")
    assert r.returncode != 0 and "FAIL" in r.stdout
