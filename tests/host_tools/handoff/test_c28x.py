"""Every bundle holds to the C28x's data model: its C (the step, the digest, the driver,
and the F28335 kit's harness, tables and port) compiles against a ``<stdint.h>`` with
exactly the C28x's type set (no 8-bit types: ``CHAR_BIT`` is 16 there), and cppcheck,
told the C28x's sizes (``tests/c28x_platform.xml``: 16-bit char and int, 32-bit long,
64-bit long long), finds nothing in it beyond the documented MISRA deviations (the MISRA
addon on the step; its warning and portability checks on all of it). For every
arithmetic and law."""

from __future__ import annotations

import shutil
import subprocess

import pytest

from gpcemu_testing import BUNDLE_KINDS, ROOT

C28X_INCLUDE = ROOT / "tests" / "c28x_include"
C28X_PLATFORM = ROOT / "tests" / "c28x_platform.xml"
SOURCES = ("gpc_ctrl.c", "gpc_test_driver.c")
KIT_SOURCES = ("f28335/gpc_kit.c", "f28335/gpc_kit_vectors.c", "f28335/port_f28335.c")
"""The F28335 kit's C: its harness, its tables and its port (TI's inline assembly apart)."""
FLAGS = ["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", f"-I{C28X_INCLUDE}", "-c"]
FLAGS += ["-I.", "-If28335"]


def _compile(folder, src: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        ["gcc", *FLAGS, src, "-o", "/dev/null"], cwd=folder, capture_output=True, text=True
    )


@pytest.mark.parametrize("kind", list(BUNDLE_KINDS))
def test_the_bundles_c_compiles_with_the_c28x_type_set(c_bundle, kind):
    for src in SOURCES + KIT_SOURCES:
        r = _compile(c_bundle(kind), src)
        assert r.returncode == 0, (kind, src, r.stderr[-2000:])


def test_an_8_bit_type_fails_against_the_c28x_type_set(c_bundle, tmp_path):
    """The header shadows the host's: the digest as it was (``uint8_t`` counters) fails."""
    d = tmp_path / "c"
    shutil.copytree(c_bundle("fixed"), d)
    dig = d / "gpc_digest.h"
    dig.write_text(dig.read_text().replace("uint16_t i;", "uint8_t i;"))
    r = _compile(d, "gpc_test_driver.c")
    assert r.returncode != 0 and "uint8_t" in r.stderr, r.stderr


needs_cppcheck = pytest.mark.skipif(
    shutil.which("cppcheck") is None, reason="needs cppcheck (make setup-tools)"
)


def _cppcheck(folder, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        ["cppcheck", f"--platform={C28X_PLATFORM}", "--std=c99", "--quiet",
         "--error-exitcode=1", *args],
        cwd=folder, capture_output=True, text=True,
    )  # fmt: skip


@needs_cppcheck
@pytest.mark.toolchain
@pytest.mark.parametrize("kind", list(BUNDLE_KINDS))
def test_cppcheck_on_the_c28x_finds_nothing_beyond_the_deviations(c_bundle, kind):
    d = c_bundle(kind)
    misra = _cppcheck(d, "--addon=misra", "--suppressions-list=misra_deviations.txt", SOURCES[0])
    assert misra.returncode == 0 and misra.stderr.strip() == "", misra.stderr[-3000:]
    checks = _cppcheck(d, "--enable=warning,portability", "-I.", "-If28335", *SOURCES, *KIT_SOURCES)
    assert checks.returncode == 0 and checks.stderr.strip() == "", checks.stderr[-3000:]


@needs_cppcheck
@pytest.mark.toolchain
def test_the_platform_is_the_c28x_s(tmp_path):
    """cppcheck reads the file as a 16-bit-int machine: a shift that is fine on the host
    is undefined there."""
    (tmp_path / "s.c").write_text("int f(void) { int x = 1; return x << 20; }\n")
    r = _cppcheck(tmp_path, "--enable=warning", "s.c")
    assert r.returncode == 1 and "16-bit" in r.stderr, r.stderr
