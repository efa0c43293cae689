"""C99 code generation: the firmware step as C for the DSP, bit for bit.

``generate(d)`` returns the files of the handoff bundle of a design
(:class:`gpcemu.handoff.arithmetic.CDesign`, in either arithmetic) as text: its parameter
header (:mod:`gpcemu.handoff.params_header`), ``gpc_ctrl.h`` / ``gpc_ctrl.c`` (state
struct, ``gpc_init``, ``gpc_step``), the arithmetic's primitives as ``gpc_arith.h``, a
test driver and a Makefile. The C is kept as real C in ``templates/``, one text for
every arithmetic: ``gpc_ctrl.c``, the digest and the driver as they are, ``gpc_ctrl.h``
and the Makefile with ``${...}`` fields filled in. The C mirrors
``firmware/gpc_core.py`` operation for operation.

Rules the generated C keeps: ``<stdint.h>`` types only (on the C28x ``int`` is 16
bits); static storage, no malloc, no recursion, no division. The Q-format step: no
float, no signed overflow (every sum is bounded by the quantiser's range analysis), no
right shift of a negative value (floor shifts are written ``~((~x) >> s)``) and no left
shift of one, every shift amount below the width. The single-precision step: ``float``
only (it builds with ``-Wdouble-promotion -Wfloat-conversion``), no libm, no fused
multiply-add (``-ffp-contract=off``), ``FLT_EVAL_METHOD == 0`` checked at compile time.
The same design gives byte-identical files.

Operation counting: built with ``-DGPC_COUNT_OPS`` every primitive increments
``gpc_op_counts[]``; ``gpcemu.handoff.cycles`` turns the counts into DSP cycles.
"""

from __future__ import annotations

import string
from importlib import resources
from pathlib import Path

from gpcemu.core.design import dsp_cost
from gpcemu.handoff.arithmetic import CArithmetic, CDesign
from gpcemu.handoff.params_header import params_header
from gpcemu_firmware import qp_layout as Q

OPS = dsp_cost.OPS
"""Operation classes counted by the Q-format instrumented build (gpcemu.handoff.cycles)."""


def template(name: str) -> str:
    """A file of ``host_tools/handoff/templates``."""
    return resources.files("gpcemu.handoff").joinpath("templates", name).read_text()


CFLAGS = "-std=c99 -O2 -Wall -Wextra -Werror -pedantic"
"""The bundle Makefile's flags (and the arithmetic's own, :attr:`CArithmetic.cflags`)."""


def _ctrl_header_text(arithmetic: CArithmetic, fields: dict) -> str:
    """``gpc_ctrl.h`` from its template: the arithmetic's word type and units, and the
    design's ``fields``."""
    q = not arithmetic.single
    words = {
        "arith_q": 1 if q else 0,
        "word": "int32_t" if q else "float",
        "rate": "rate" if q else "deg/s",
        "code": "code format" if q else "code",
        "code_note": ": code format" if q else "",
    }
    common = {
        "n_ops": len(arithmetic.ops),
        "ops": ", ".join(arithmetic.ops),
        "ovf_field": (
            "    uint32_t ovf_count;  /* 32-bit saturations (zero by the range analysis) */\n"
            if arithmetic.has_ovf
            else ""
        ),
    }
    return string.Template(template("gpc_ctrl.h")).substitute(words | common | fields)


def static_files(arithmetic: CArithmetic) -> dict[str, str]:
    """The bundle's files that are one text for every arithmetic (``gpc_ctrl.c``, the
    digest, the test driver), its arithmetic's primitives as ``gpc_arith.h`` and its
    Makefile."""
    files = {name: template(name) for name in STATIC_FILES}
    files["gpc_arith.h"] = template(arithmetic.header)
    single = arithmetic.single
    note = (
        "# Single precision: -ffp-contract=off, no fused multiply-add (the C28x has none).\n"
        "# Add -DGPC_FPU_FTZ to CFLAGS when your FPU flushes subnormal results itself.\n"
    )
    flags = CFLAGS + (" \\\n\t" + " ".join(arithmetic.cflags) if arithmetic.cflags else "")
    files["Makefile"] = string.Template(template("Makefile")).substitute(
        make_note=note if single else "", cflags=flags
    )
    return files


def ctrl_header(d: CDesign) -> str:
    """``gpc_ctrl.h`` of the design ``d``: the API, from its template."""
    qp_defines = qp_fields = ""
    single = d.arithmetic.single
    word = "float" if single else "int32_t"
    if d.qp is not None:
        qp_defines = (
            f"#define GPC_QP_ROWS {Q.GROUPS * d.qp_p}  /* the constrained problem's rows: "
            f"{Q.GROUPS} groups of p */\n"
        )
        rate = "deg/s" if single else "rate"
        mult = f": Q{d.qq.formats['QD']}" if d.qq is not None else ""
        qp_fields = (
            f"    {word} qp_sp;     /* the set-point of the previous period: {rate} */\n"
            f"    {word} qp_step;   /* set-point minus rate at its last change: {rate} */\n"
            f"    {word} qp_y[GPC_QP_ROWS];  /* multipliers of the scaled rows{mult} */\n"
        )
    if single:
        api, contract = "", "deg/s, finite (a NaN or an infinity is outside the contract)"
    else:
        assert d.qz is not None
        qy, qu = d.qz.qy, d.qz.qu
        api = (
            f"#define GPC_RATE_Q {qy}     /* rate_meas and rate_ref: deg/s in Q{qy} */\n"
            f"#define GPC_CODE_Q {qu}     /* the internal code u: Q{qu}; gpc_step returns "
            "whole codes */\n"
        )
        contract = f"deg/s in Q{qy} (GPC_RATE_Q)"
    return _ctrl_header_text(
        d.arithmetic,
        {
            "qp_defines": qp_defines,
            "qp_fields": qp_fields,
            "api_defines": api,
            "rate_contract": contract,
            "nb_words": max(1, d.nb),
            "na1": d.na1,
        },
    )


STATIC_FILES = ("gpc_ctrl.c", "gpc_digest.h", "gpc_test_driver.c")
"""Bundle files that are one template for every arithmetic, as it is (the design is in
the headers)."""


def generate(d: CDesign) -> dict[str, str]:
    """The C sources of the handoff bundle of the design ``d`` in its arithmetic, by file
    name (vectors and README apart)."""
    files = {"gpc_params.h": params_header(d), "gpc_ctrl.h": ctrl_header(d)}
    files.update(static_files(d.arithmetic))
    return files


def is_single_precision(bundle: str | Path) -> bool:
    """Whether the bundle in the folder ``bundle`` is the single-precision step's (its
    ``gpc_ctrl.h`` says ``GPC_ARITH_Q 0``)."""
    return "#define GPC_ARITH_Q 0 " in Path(bundle, "gpc_ctrl.h").read_text()
