"""The bundle's kit on an AVR ATmega2560 (16-bit ``int``) in simavr, and the AVR cost
model measured there.

The bundle's ``gpc_ctrl.c`` with the bundle's F28335 kit (``f28335/gpc_kit.c``, one
harness source for every target) and gpcemu's AVR port (``targets/avr/port_avr.c``),
built with ``avr-gcc -std=c99 -Wall -Wextra -Werror -pedantic -Wconversion -Os``. The
bundle's vectors go into far flash (``gpc_kit_vectors.c``, written from ``vectors.txt``;
the one file that needs GNU C, for its ``__memx`` address space); the kit checks every
code and state digest and the tables' digest, and times every call with Timer 1 at the
CPU clock (min, median, max).
"""

from __future__ import annotations

import re
import shutil
from pathlib import Path

from gpcemu.handoff import kit
from gpcemu.targets.common import (
    AVR_MCU_HEADER_DIR,
    CFLAGS,
    NO_LIBRARY_CALLS,
    TargetError,
    in_work,
    kit_evidence,
    kit_result,
    port_files,
    run_tool,
)

VECTORS_PER_CHUNK = 2000  # 32000 bytes: under AVR's object size limit


def avr_vectors(text: str) -> str:
    """The kit's ``gpc_kit_vectors.c`` for the AVR: the tables in far flash, in chunks
    (``__memx``: GNU C), behind the interface of the bundle's ``gpc_kit_vectors.h``."""
    resets, vecs = kit.vector_words(text)
    c = [
        "/* gpc_kit_vectors.c for the ATmega2560: the vectors in far flash (gpcemu). */",
        '#include "gpc_kit_vectors.h"',
        *kit.counts(resets, vecs),
    ]
    ch = VECTORS_PER_CHUNK
    n_ch = max(-(-len(vecs) // ch), 1)
    for k in range(n_ch):
        part = vecs[k * ch : (k + 1) * ch] or [(0, 0, 0, 0)]
        c.append(f"static const __memx struct gpc_kit_vec chunk{k}[{len(part)}] = {{")
        c += ["    {" + ", ".join(f"UINT32_C({w})" for w in v) + "}," for v in part]
        c.append("};")
    c += [
        "void gpc_kit_vector(uint32_t k, struct gpc_kit_vec *v)",
        "{",
        f"    uint16_t i = (uint16_t)(k % {ch}U);",
        f"    switch ((uint16_t)(k / {ch}U)) {{",
    ]
    c += [f"    case {k}u: *v = chunk{k}[i]; break;" for k in range(n_ch)]
    c += ["    default: *v = chunk0[0]; break;", "    }", "}", ""]
    return "\n".join(c)


AVR_KIT_SAMPLES = 512
"""The calls the AVR keeps for the kit's median (a word each: 2 KB of its 8 KB)."""


@in_work("gpcemu-avr-")
def run_avr(
    bundle: str | Path,
    work: str | Path | None = None,
    vectors: str | None = None,
    first: int | None = None,
) -> dict:
    """The bundle's kit (``f28335/gpc_kit.c``) on the ATmega2560 in simavr, with
    gpcemu's AVR port: every vector, or the ``first`` ones (their evidence then written
    for them); ``vectors`` replaces the text the tables hold, against the bundle's
    evidence (a planted corruption or truncation)."""
    b = Path(bundle).resolve()
    assert work is not None  # in_work made it a folder
    w = Path(work)
    (w / "gpc_kit_vectors.c").write_text(avr_vectors(kit_evidence(b, w, first, vectors)))
    for name in ("port_avr.c", "avr_console.h"):
        shutil.copy(port_files("avr") / name, w / name)
    mcu = ["-mmcu=atmega2560", "-DF_CPU=16000000UL", "-Os", *NO_LIBRARY_CALLS]
    mcu.append(f"-DGPC_KIT_SAMPLES={AVR_KIT_SAMPLES}u")
    inc = [f"-I{w}", f"-I{b}", f"-I{b / kit.KIT_DIR}", f"-I{AVR_MCU_HEADER_DIR}"]
    for src, std in (
        (b / "gpc_ctrl.c", "-std=c99"),
        (b / kit.KIT_DIR / "gpc_kit.c", "-std=c99"),
        (w / "port_avr.c", "-std=c99"),
        (w / "gpc_kit_vectors.c", "-std=gnu99"),
    ):
        flags = [f if f != "-std=c99" else std for f in CFLAGS]
        run_tool(["avr-gcc", *mcu, *flags, *inc, "-c", str(src), "-o", f"{src.stem}.o"], w)
    objs = ["gpc_kit.o", "gpc_ctrl.o", "port_avr.o", "gpc_kit_vectors.o"]
    run_tool(
        ["avr-gcc", "-mmcu=atmega2560", "-Wl,--section-start=.mmcu=0x910000"]
        + ["-o", "kit.elf", *objs],
        w,
    )
    r = run_tool(["simavr", "kit.elf"], w)
    return kit_result(r.stdout + r.stderr, "avr-atmega2560")


AVR_BRANCH_CYCLES = 5
"""A loop iteration or test on the AVR: a taken BRNE (2 cycles) and the CP/CPC compare of
a 16-bit counter with its increment (3), from the AVR instruction set's cycle counts."""


@in_work("gpcemu-avrcal-")
def avr_op_costs(bundle: str | Path, work: str | Path | None = None) -> dict[str, dict]:
    """The AVR cost of each operation class of the bundle's step, measured in simavr by
    ``targets/avr/calib.c`` on the bundle's own primitives (built as the step is built),
    with the instruction set's figure for a branch; each with its source."""
    b = Path(bundle).resolve()
    assert work is not None  # in_work made it a folder
    w = Path(work)
    for name in ("calib.c", "avr_console.h"):
        shutil.copy(port_files("avr") / name, w / name)
    run_tool(
        [
            "avr-gcc",
            "-mmcu=atmega2560",
            "-DF_CPU=16000000UL",
            "-Os",
            *CFLAGS,
            f"-I{b}",
            f"-I{AVR_MCU_HEADER_DIR}",
            "-Wl,--section-start=.mmcu=0x910000",
            "-o",
            "calib.elf",
            "calib.c",
        ],
        w,
    )
    r = run_tool(["simavr", "calib.elf"], w)
    out = {}
    for name, total, n in re.findall(r"COST (\w+) (\d+) (\d+)", r.stdout + r.stderr):
        out[name] = {
            "cycles": int(total) / int(n),
            "source": "measured in simavr: the bundle's "
            "own primitive, as the step uses it (targets/avr/calib.c)",
        }
    if len(out) != 7:
        raise TargetError(f"the AVR calibration gave {sorted(out)}")
    out["branch"] = {
        "cycles": AVR_BRANCH_CYCLES,
        "source": "AVR instruction set: taken BRNE 2 cycles, CP/CPC and the counter's increment 3",
    }
    return out


def avr_cycle_check(bundle: str | Path, counts: dict[str, float], measured: dict) -> dict:
    """Predicted cycles of one call (the instrumented build's operation counts times the
    AVR cost model) against the cycles simavr measured; ``ratio`` = predicted/measured."""
    costs = avr_op_costs(bundle)
    predicted = sum(counts[k] * costs[k]["cycles"] for k in counts)
    return {
        "predicted": predicted,
        "measured_mean": measured["mean"],
        "measured_median": measured["median"],
        "measured_min": measured["min"],
        "measured_max": measured["max"],
        "ratio": predicted / measured["mean"],
        "cost_model": costs,
    }
