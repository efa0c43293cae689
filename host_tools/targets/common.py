"""What every target run shares: the toolchains and their flags, a run's work folder, the
bundle's F28335 kit's evidence and report (the same harness source on every target), and
the kit on the host (:func:`run_host`, so every test run runs the kit's code). The AVR in
simavr is :mod:`gpcemu.targets.avr_sim`, the Cortex-M4 in QEMU
:mod:`gpcemu.targets.m4_qemu`, ``make targets`` :mod:`gpcemu.targets.run`."""

from __future__ import annotations

import functools
import re
import shutil
import subprocess
from importlib import resources
from pathlib import Path

from gpcemu.handoff import kit
from gpcemu.handoff.digest import vectors_header
from gpcemu.output.errors import ToolError
from gpcemu.output.workdir import work_folder

CFLAGS = ["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-Wconversion"]
AVR_TOOLS = ("avr-gcc", "simavr")
ARM_TOOLS = ("arm-none-eabi-gcc", "qemu-system-arm")
NO_LIBRARY_CALLS = ["-fno-tree-loop-distribute-patterns"]
"""GCC turns a loop that only zeroes an array (``gpc_init``'s of the constrained step's
multipliers) into a call of ``memset`` unless told not to; the step's own code calls
nothing, and the targets are built so that the object shows it."""
AVR_MCU_HEADER_DIR = "/usr/include/simavr/avr"  # avr_mcu_section.h (Debian libsimavr-dev)


class TargetError(ToolError):
    """A target tool failed (message has its command and output)."""


def missing(tools: tuple[str, ...]) -> list[str]:
    """The tools not on PATH (``make setup-tools`` installs them)."""
    out = [t for t in tools if shutil.which(t) is None]
    if tools is AVR_TOOLS and not Path(AVR_MCU_HEADER_DIR, "avr_mcu_section.h").exists():
        out.append("libsimavr-dev")
    return out


def in_work(prefix: str):
    """Decorate a run whose second argument is its ``work`` folder: the caller's (kept)
    or, when ``None``, a temporary folder named ``prefix...``, removed when the run
    ends (:func:`gpcemu.output.workdir.work_folder`)."""

    def decorate(run):
        @functools.wraps(run)
        def in_its_folder(bundle, work=None, *args, **kwargs):
            with work_folder(work, prefix) as w:
                return run(bundle, w, *args, **kwargs)

        return in_its_folder

    return decorate


def port_files(kind: str) -> Path:
    """gpcemu's files for a target (``targets/KIND/``: ports, start-up, linker script)."""
    return Path(str(resources.files("gpcemu.targets").joinpath(kind)))


def run_tool(cmd: list[str], cwd: Path, timeout: float = 900) -> subprocess.CompletedProcess:
    """``cmd`` in ``cwd``; a compiler that fails raises :class:`TargetError` with its message."""
    r = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, timeout=timeout)
    if r.returncode != 0 and cmd[0].endswith("cc"):  # a compiler: its message
        raise TargetError(f"{' '.join(cmd)}\n{r.stdout}{r.stderr}")
    return r


def head_vectors(text: str, n: int) -> str:
    """The bundle's vectors up to the n-th (with their resets).

    >>> head_vectors("# c\\nR\\nV 1 2 3 4\\nV 5 6 7 8\\nR\\nV 9 10 11 12\\n", 1)
    '# c\\nR\\nV 1 2 3 4\\n'
    """
    out, seen = [], 0
    for line in text.splitlines():
        if line.startswith("V"):
            if seen == n:
                break
            seen += 1
        out.append(line)
    return "\n".join(out) + "\n"


def kit_evidence(b: Path, w: Path, first: int | None, vectors: str | None) -> str:
    """The vectors' text the kit's tables hold, and where their evidence is: the bundle's
    ``gpc_vectors.h``, or, for a deliberate ``first`` vectors, one written for them."""
    text = vectors if vectors is not None else (b / "vectors.txt").read_text()
    if first is not None:
        text = head_vectors(text, first)
        (w / "gpc_vectors.h").write_text(vectors_header(text))
    return text


def kit_result(out: str, target: str) -> dict:
    """The kit's report (``f28335/gpc_kit.c``) as a dict."""
    m = re.search(
        r"GPC-KIT vectors (\d+) of (\d+), table (ok|differs), mismatches (\d+), "
        r"first (\d+) (code|state|-)",
        out,
    )
    cy = re.search(
        r"GPC-KIT cycles min (\d+) median (\d+) max (\d+) of (\d+) calls, sum (\d+), "
        r"overhead (\d+)",
        out,
    )
    verdict = re.search(r"GPC-KIT (PASS|FAIL)", out)
    if not (m and cy and verdict):
        raise TargetError(f"the kit gave no report on {target}:\n{out}")
    n, expected, table, bad, first, what = m.groups()
    lo, median, hi, of, total, ovh = (int(x) for x in cy.groups())
    return {
        "target": target,
        "passed": verdict.group(1) == "PASS",
        "vectors": int(n),
        "expected": int(expected),
        "table_ok": table == "ok",
        "mismatches": int(bad),
        "first_mismatch": int(first) or None,
        "what": None if what == "-" else what,
        "cycles": {
            "min": lo,
            "median": median,
            "max": hi,
            "mean": total / int(n) if int(n) else 0.0,
            "median_of": of,
            "calls": int(n),
            "overhead": ovh,
        },
    }


@in_work("gpcemu-kit-")
def run_host(
    bundle: str | Path,
    work: str | Path | None = None,
    vectors: str | None = None,
    first: int | None = None,
) -> dict:
    """The bundle's kit built with the host's ``cc`` and gpcemu's host port
    (``targets/host/port_host.c``) and run: ``vectors`` and ``first`` as for
    :func:`run_avr`. Spans in nanoseconds, not cycles."""
    b = Path(bundle).resolve()
    assert work is not None  # in_work made it a folder
    w = Path(work)
    text = kit_evidence(b, w, first, vectors)
    (w / "gpc_kit_vectors.c").write_text(kit.vectors_source(*kit.vector_words(text)))
    shutil.copy(port_files("host") / "port_host.c", w / "port_host.c")
    inc = [f"-I{w}", f"-I{b}", f"-I{b / kit.KIT_DIR}"]
    srcs = [str(b / "gpc_ctrl.c"), str(b / kit.KIT_DIR / "gpc_kit.c"), "gpc_kit_vectors.c"]
    run_tool(
        ["cc", *CFLAGS, "-O2", "-ffp-contract=off", *inc, "-o", "gpc_kit", *srcs, "port_host.c"], w
    )
    r = subprocess.run([str(w / "gpc_kit")], cwd=w, capture_output=True, text=True, timeout=300)
    return kit_result(r.stdout + r.stderr, "host") | {"exit_code": r.returncode}
