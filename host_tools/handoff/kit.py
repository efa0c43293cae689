"""The F28335 target kit every bundle carries, in its folder ``f28335/``.

One harness text (``templates/kit/gpc_kit.c``) replays the bundle's vectors from const
tables on a chip, checks every code and state digest, times every call and leaves the
result in a struct a debugger reads; a port file supplies the timer, the output and the
end (``port_f28335.c`` for the DSP28335 in the kit; gpcemu's AVR and Cortex-M4 runs
build the same ``gpc_kit.c`` with ports of their own). What differs between the
arithmetics is data here: the rates' words (two's complement Q-format words or float
bit patterns, :data:`ARITHMETICS`) and the float operations the compiler may allow.

>>> vector_words("# c\\nR\\nV -1 0x40a00000 7 9\\nR\\n")
([0, 1], [(4294967295, 1084227584, 7, 9)])
"""

from __future__ import annotations

import string
from dataclasses import dataclass
from importlib import resources

KIT_DIR = "f28335"
"""The kit's folder inside the bundle."""
STATIC = ("gpc_kit.c", "gpc_kit.h", "gpc_kit_port.h", "port_f28335.c", "F28335_RAM.cmd")
"""The kit's files that are the templates as they are."""
WORD = 0xFFFFFFFF


@dataclass(frozen=True)
class KitArithmetic:
    """What the kit's text takes from the bundle's arithmetic."""

    name: str
    float32: bool
    """The step's rates are floats (the tables hold their bit patterns)."""
    float_ops: str
    """``cl2000 --float_operations_allowed``: ``none`` for the integer step."""


ARITHMETICS = {
    "fixed": KitArithmetic("Q-format int32", False, "none"),
    "float32": KitArithmetic("float32 (FPU32)", True, "32"),
}


def _template(name: str) -> str:
    return resources.files("gpcemu.handoff").joinpath("templates", "kit", name).read_text()


def vector_words(text: str) -> tuple[list[int], list[tuple[int, int, int, int]]]:
    """``vectors.txt`` as the drivers read it: the index of the next vector at each reset
    (``R``), and each vector's four words (meas, ref, code, digest) modulo 2^32."""
    resets: list[int] = []
    vecs: list[tuple[int, int, int, int]] = []
    for line in text.splitlines():
        if line.startswith("R"):
            resets.append(len(vecs))
        elif line.startswith("V"):
            a, b, c, d = (int(x, 0) & WORD for x in line.split()[1:5])
            vecs.append((a, b, c, d))
    return resets, vecs


def vectors_header(arith: KitArithmetic) -> str:
    """``gpc_kit_vectors.h``: the tables' interface, the same for every port."""
    return "\n".join(
        [
            "/* gpc_kit_vectors.h: part of the gpcemu handoff, the target kit: the bundle's",
            " * vectors as tables (gpc_kit_vectors.c on the DSP; gpcemu writes an AVR's in far",
            " * flash). Each vector is vectors.txt's four words: the two rates (as the step takes",
            " * them: "
            + ("float bit patterns" if arith.float32 else "two's complement words")
            + "), the code, the state digest. */",
            "#ifndef GPC_KIT_VECTORS_H",
            "#define GPC_KIT_VECTORS_H",
            "",
            "#include <stdint.h>",
            "",
            f"#define GPC_KIT_FLOAT32 {int(arith.float32)}  /* {arith.name} */",
            "",
            "struct gpc_kit_vec { uint32_t meas, ref, code, digest; };",
            "extern const uint32_t gpc_kit_n_vectors;     /* the tables' vectors */",
            "extern const uint32_t gpc_kit_n_segments;    /* resets (R lines) */",
            "extern const uint32_t gpc_kit_segment_start[];  /* each reset's first vector */",
            "void gpc_kit_vector(uint32_t k, struct gpc_kit_vec *v);  /* the k-th, from 0 */",
            "",
            "#endif",
            "",
        ]
    )


def counts(resets: list[int], vecs: list) -> list[str]:
    """The tables' counts and reset indices as C definitions (every port's tables)."""
    return [
        f"const uint32_t gpc_kit_n_vectors = UINT32_C({len(vecs)});",
        f"const uint32_t gpc_kit_n_segments = UINT32_C({len(resets)});",
        f"const uint32_t gpc_kit_segment_start[{max(len(resets), 1)}] = {{"
        + (", ".join(f"UINT32_C({k})" for k in resets) or "UINT32_C(0)")
        + "};",
    ]


def _row(v: tuple[int, int, int, int]) -> str:
    return "    {" + ", ".join(f"0x{w:08X}U" for w in v) + "},"


def vectors_source(resets: list[int], vecs: list) -> str:
    """``gpc_kit_vectors.c``: the tables in const memory (on the C28x in the section
    ``gpc_kit_vectors``, which ``F28335_RAM.cmd`` puts in flash)."""
    return "\n".join(
        [
            "/* gpc_kit_vectors.c: part of the gpcemu handoff, written with vectors.txt. */",
            '#include "gpc_kit_vectors.h"',
            "",
            *counts(resets, vecs),
            "",
            "#ifdef __TI_COMPILER_VERSION__",
            '#pragma DATA_SECTION(gpc_kit_table, "gpc_kit_vectors")',
            "#endif",
            f"static const struct gpc_kit_vec gpc_kit_table[{len(vecs)}] = {{",
            *(_row(v) for v in vecs),
            "};",
            "",
            "void gpc_kit_vector(uint32_t k, struct gpc_kit_vec *v)",
            "{",
            "    *v = gpc_kit_table[k];",
            "}",
            "",
        ]
    )


def files(vectors_txt: str, arith: KitArithmetic, n_vectors: int) -> dict[str, str]:
    """The kit's files, by their path in the bundle."""
    resets, vecs = vector_words(vectors_txt)
    if len(vecs) != n_vectors:
        raise ValueError("the kit's tables hold other vectors than the bundle's")
    out = {name: _template(name) for name in STATIC}
    out["gpc_kit_vectors.h"] = vectors_header(arith)
    out["gpc_kit_vectors.c"] = vectors_source(resets, vecs)
    fill = {"arithmetic": arith.name, "float_ops": arith.float_ops, "n_vectors": n_vectors}
    for name in ("Makefile", "README.md"):
        out[name] = string.Template(_template(name)).substitute(fill)
    return {f"{KIT_DIR}/{name}": text for name, text in out.items()}
