"""MISRA C:2012 on the generated C, with cppcheck's addon: for every preset and shapes at
the edges of the layout, the findings are exactly the documented deviations (none stale,
none new), ``make misra`` passes, and a violation planted in the C fails it."""

from __future__ import annotations

import shutil
import subprocess

import pytest

from gpcemu.core.config import resolve
from gpcemu.core.schema import PRESETS
from gpcemu.handoff import misra
from gpcemu.handoff.bundle import write_bundle

pytestmark = [
    pytest.mark.toolchain,
    pytest.mark.skipif(
        shutil.which("cppcheck") is None, reason="needs cppcheck (make setup-tools)"
    ),
]
SHAPES = {
    **{name: (name, []) for name in PRESETS},
    "p1-no-correction": (None, ["controller.p=1", "controller.correction='none'"]),
    "p16": (None, ["controller.p=16"]),
    "qp": (None, ["controller.constraints=qp", "controller.envelope=step"]),
    "float32": (None, ["sim.controller=float32"]),
    "float32-qp": (
        None,
        ["sim.controller=float32", "controller.constraints=qp", "controller.envelope=step"],
    ),
    "float32-p1-no-correction": (
        None,
        ["sim.controller=float32", "controller.p=1", "controller.correction='none'"],
    ),
}


def _deviation_lines(folder) -> list[tuple[str, str, int]]:
    out = []
    for line in (folder / "misra_deviations.txt").read_text().splitlines():
        if line.startswith("misra-c2012-"):
            rule, file, n = line.removeprefix("misra-c2012-").split(":")
            out.append((rule, file.lstrip("*"), int(n)))
    return sorted(out)


@pytest.mark.parametrize("name", list(SHAPES))
def test_the_findings_are_the_documented_deviations(tmp_path, name):
    preset, sets = SHAPES[name]
    d = tmp_path / "c"
    cfg = resolve(preset, overrides=sets)
    write_bundle(cfg, str(d))
    devs = misra.DEVIATIONS_F32 if cfg.sim.controller == "float32" else misra.DEVIATIONS
    found = misra.findings(d)  # one cppcheck run unsuppressed (each takes seconds)
    assert found == _deviation_lines(d)  # every deviation occurs, nothing else
    assert {r for r, _, _ in found} == {x.rule for x in devs}
    # suppressed, as the user runs it: cppcheck exits 1 on any finding left (the same
    # command as misra.findings(d, suppress=True))
    r = subprocess.run(["make", "-C", str(d), "misra"], capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
    readme = (d / "README.md").read_text()
    assert all(f"| {x.rule} | `{x.file}`" in readme for x in devs)


def test_a_new_violation_fails_make_misra(tmp_path):
    d = tmp_path / "c"
    write_bundle(resolve(), str(d))
    c = d / "gpc_ctrl.c"
    c.write_text(c.read_text() + "\nint32_t gpc_extra(int32_t a)\n{\n    int32_t b, k;\n"
                 "    b = a; k = b;\n    return k;\n}\n")  # fmt: skip
    r = subprocess.run(["make", "-C", str(d), "misra"], capture_output=True, text=True)
    assert r.returncode != 0 and "misra-c2012-" in r.stderr, r.stdout + r.stderr
