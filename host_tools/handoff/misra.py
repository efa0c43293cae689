"""MISRA C:2012 for the generated C: the deviations it takes, and cppcheck's check of it.

The generated step (``gpc_ctrl.c`` with ``gpc_ctrl.h`` and ``gpc_params.h``) is written to
satisfy cppcheck's MISRA C:2012 addon but for the deliberate deviations of
:data:`DEVIATIONS`, each with its rule (by number: the rule texts are licensed), where it
occurs and why it is safe. The bundle carries them as a cppcheck suppressions list
(``misra_deviations.txt``) that names every line they cover, computed when the bundle is
written, so a new finding on any other line, or of any other rule, fails
``make -C DIR misra``. The test driver (``gpc_test_driver.c``, stdio and all) is not
product code and is not checked.
"""

from __future__ import annotations

import re
import shutil
import subprocess
from dataclasses import dataclass
from pathlib import Path


@dataclass(frozen=True)
class Deviation:
    """One deliberate deviation: the rule, the file, the lines it covers (those that
    ``marker``, a regular expression, matches) and why it is safe."""

    rule: str
    file: str
    marker: str
    where: str
    why: str


ONE_READER = r"gpc_(k|F|H|qp_(sm|eps|ub_soft|beta|kf|hinv))\["
"""The tables of ``gpc_params.h`` that one function of the step reads (rule 8.9 asks for
block scope); the constrained step's ``gpc_qp_sa``, ``_sc`` and ``_gs`` are read by
several and are no deviation."""

DEVIATIONS = (
    Deviation(
        "10.1",
        "gpc_arith.h",
        re.escape("return (x < 0) ? ~((~x) >> s) : (x >> s);"),
        "`gpc_floor_shift`",
        "a right shift and a complement of a signed 64-bit value: the floor division by "
        "2^s that IQmath-style rounding needs. Only a non-negative value is shifted (the "
        "negative branch shifts `~x`, which is non-negative), so no implementation-defined "
        "shift of a negative number occurs; Frama-C EVA proves it free of run-time errors.",
    ),
    Deviation(
        "8.9",
        "gpc_params.h",
        r"static const (int32_t|float) " + ONE_READER,
        "the constant tables one function reads: `gpc_k`, `gpc_F`, `gpc_H` (and the "
        "constrained step's `gpc_qp_sm`, `_eps`, `_ub_soft`, `_beta`, `_kf`, `_hinv`)",
        "defined at file scope in the generated parameters header, although one function "
        "reads each: the design's numbers stay in the one file a reviewer compares with "
        "`gpcemu quantize`; they are `static const` and so private to the step.",
    ),
    Deviation(
        "2.5",
        "gpc_ctrl.h",
        re.escape("#define GPC_RATE_Q "),
        "`GPC_RATE_Q`",
        "an interface macro for the integrating code (the Q format of the rate words), "
        "unused by the step itself.",
    ),
    Deviation(
        "2.5",
        "gpc_ctrl.h",
        re.escape("#define GPC_CODE_Q "),
        "`GPC_CODE_Q`",
        "an interface macro for the integrating code (the internal code's Q format).",
    ),
    Deviation(
        "2.5",
        "gpc_ctrl.h",
        re.escape("#define GPC_CALL_HZ "),
        "`GPC_CALL_HZ`",
        "an interface macro for the integrating code (the rate to call the step at).",
    ),
)
DEVIATIONS_F32 = (DEVIATIONS[1], DEVIATIONS[4])
"""The single-precision step's deviations: the constant tables and ``GPC_CALL_HZ``; its
primitives have no floor shift, its API no Q-format macros."""
CHECKED = ("gpc_ctrl.c",)
"""The translation units checked (with the headers they include)."""
FINDING = re.compile(r"^(?P<file>[^:\n]+):(?P<line>\d+):\d+: .*\[misra-c2012-(?P<rule>[\d.]+)\]")


def suppressions(files: dict[str, str], deviations: tuple = DEVIATIONS) -> str:
    """The cppcheck suppressions list of :data:`DEVIATIONS` for the bundle's ``files``:
    one line per covered line, so that nothing else is suppressed."""
    out = ["# MISRA C:2012 deviations of this bundle (rules by number); see README.md"]
    for d in deviations:
        lines = [
            i for i, text in enumerate(files[d.file].splitlines(), 1) if re.search(d.marker, text)
        ]
        if not lines:
            raise ValueError(f"deviation {d.rule}: '{d.marker}' not in {d.file}")
        out += [f"misra-c2012-{d.rule}:*{d.file}:{i}" for i in lines]
    return "\n".join(out) + "\n"


def markdown(deviations: tuple = DEVIATIONS) -> str:
    """The deviations as the bundle's README lists them."""
    rows = [f"| {d.rule} | `{d.file}`: {d.where} | {d.why} |" for d in deviations]
    return "\n".join(["| rule | where | why it is safe |", "|---|---|---|", *rows])


def cppcheck_command(folder: str | Path, suppress: bool = True) -> list[str]:
    """The check ``make misra`` runs (without the deviations: every finding)."""
    cmd = ["cppcheck", "--addon=misra", "--std=c99", "--quiet"]
    if suppress:
        cmd += ["--error-exitcode=1", "--suppressions-list=misra_deviations.txt"]
    return [*cmd, *CHECKED]


def findings(folder: str | Path, suppress: bool = False) -> list[tuple[str, str, int]]:
    """``(rule, file, line)`` of every MISRA finding in the bundle at ``folder``, the
    deviations included unless ``suppress``."""
    if shutil.which("cppcheck") is None:
        raise FileNotFoundError("cppcheck")
    r = subprocess.run(
        cppcheck_command(folder, suppress), cwd=folder, capture_output=True, text=True
    )
    out = []
    for line in r.stderr.splitlines():
        m = FINDING.match(line)
        if m:
            out.append((m["rule"], Path(m["file"]).name, int(m["line"])))
    return sorted(set(out))
