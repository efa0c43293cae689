"""C99 code generation for the single-precision firmware (``firmware/gpc_step_f32.py``).

``generate_f32(prm32)`` returns the bundle's C as text, from ``templates/f32/``: a
parameter header whose every constant is a hexadecimal float literal (exact: the single
the emulator holds, the decimal value in a comment), ``gpc_ctrl.h`` / ``gpc_ctrl.c``, the
test driver and the Makefile. Rules the generated C keeps: ``float`` only (no
``double``: it builds with ``-Wdouble-promotion -Wfloat-conversion``), no division, no
libm and no library call, static storage, no fused multiply-add
(``-ffp-contract=off``), ``FLT_EVAL_METHOD == 0`` checked at compile time. The same
design gives byte-identical files.

Operation counting: built with ``-DGPC_COUNT_OPS`` every primitive increments
``gpc_op_counts[]`` (:data:`OPS_F32`); :mod:`host_tools.design.fpu_cost` prices them on
the C28x FPU.
"""

from __future__ import annotations

import string

import numpy as np

from firmware import layout as L
from firmware import qp_layout as Q
from firmware.layout import P_MAX
from host_tools.design.fpu_cost import OPS_F32
from host_tools.handoff.codegen import template


def hex_float(v: float | np.floating) -> str:
    """A single as an exact C99 hexadecimal float literal.

    >>> hex_float(0.10000000149011612), hex_float(-3.0), hex_float(0.0)
    ('0x1.99999ap-4f', '(-0x1.8p+1f)', '0x0p+0f')
    """
    x = float(np.float32(v))
    if x != float(v):
        raise ValueError(f"{v!r} is not a single")
    if x == 0.0:
        return "0x0p+0f"
    mant, exp = abs(x).hex()[2:].split("p")
    mant = mant.rstrip("0").rstrip(".")
    lit = f"0x{mant}p{exp}f"
    assert float.fromhex(lit[:-1]) == abs(x)
    return f"(-{lit})" if x < 0 else lit


def _array(name: str, rows: np.ndarray, what: str, matrix: bool = False) -> str:
    rows = np.atleast_2d(rows)
    lines = [f"/* {name}: {what} */"]
    if not matrix:
        lines.append(
            f"static const float {name}[{rows.shape[1]}] = "
            f"{{{', '.join(hex_float(v) for v in rows[0])}}};"
        )
        lines.append(f"/*   = {{{', '.join(f'{v:.9g}' for v in rows[0])}}} */")
        return "\n".join(lines)
    lines.append(f"static const float {name}[{rows.shape[0]}][{rows.shape[1]}] = {{")
    for r in rows:
        lines.append(
            "    {"
            + ", ".join(hex_float(v) for v in r)
            + "},  /* "
            + ", ".join(f"{v:.9g}" for v in r)
            + " */"
        )
    lines.append("};")
    return "\n".join(lines)


SCALARS = (
    ("GPC_ALPHA", L.PRM_ALPHA, "alpha"),
    ("GPC_OMA", L.PRM_OMA, "1 - alpha"),
    ("GPC_KC", L.PRM_KC, "correction weight in the increment, code per deg/s"),
    ("GPC_C1", L.PRM_C1, "correction weight in the one-step prediction"),
    ("GPC_G1", L.PRM_G1, "g_1 = b0, deg/s per code"),
    ("GPC_DU_MAX", L.PRM_DU_MAX, "increment bound, code"),
    ("GPC_U_MAX", L.PRM_U_MAX, "code bound"),
    ("GPC_E_MAX", L.PRM_E_MAX, "bound of e and E, deg/s"),
    ("GPC_RATE_MAX", L.PRM_RATE_MAX, "rate full scale, deg/s"),
)


def qp_params_f32(qp: np.ndarray | None, p: int) -> list[str]:
    """The constrained step's part of ``gpc_params.h`` (``GPC_QP 0`` without one)."""
    if qp is None:
        return ["#define GPC_QP 0  /* the clamp step */", ""]
    n = int(qp[Q.QP_N])
    out = [
        "#define GPC_QP 1  /* the constrained step (GPAD) */",
        f"#define GPC_QP_N {n}  /* iterations */",
        f"#define GPC_QP_ENV {int(qp[Q.QP_ENV])}  /* 1: the envelope, overshoot side */",
    ]
    out += [
        f"#define {name} {hex_float(qp[idx])}  /* {float(qp[idx]):.9g}: {what} */"
        for name, idx, what in (
            ("GPC_QP_PCT", Q.QP_PCT, "envelope, a fraction of the step"),
            ("GPC_QP_RLIM", Q.QP_RLIM, "rate bound, deg/s (0: none)"),
            ("GPC_QP_STEP", Q.QP_STEP, "step size of the multiplier update"),
            ("GPC_QP_UB_HARD", Q.QP_UB_HARD, "hard rows' multiplier bound"),
        )
    ]
    for name, at, what in (
        ("gpc_qp_sa", Q.QP_SA, "scale of the increment rows"),
        ("gpc_qp_sc", Q.QP_SC, "scale of the code rows"),
        ("gpc_qp_sm", Q.QP_SM, "scale of the rate rows"),
        ("gpc_qp_eps", Q.QP_EPS, "correction weight of each row"),
        ("gpc_qp_ub_soft", Q.QP_UB_SOFT, "rate rows' multiplier bound"),
    ):
        out += ["", _array(name, qp[at : at + p], what)]
    out += ["", _array("gpc_qp_beta", qp[Q.QP_BETA : Q.QP_BETA + n], "momentum")]
    for name, at, what in (
        ("gpc_qp_kf", Q.QP_KF, "unconstrained moves per row error"),
        ("gpc_qp_hinv", Q.QP_HINV, "H^-1"),
        ("gpc_qp_gs", Q.QP_GS, "scaled rate rows S_j g_(j-i)"),
    ):
        rows = np.array([qp[at + i * P_MAX : at + i * P_MAX + p] for i in range(p)])
        out += ["", _array(name, rows, what, True)]
    return [*out, ""]


def params_header_f32(prm: np.ndarray, qp: np.ndarray | None = None) -> str:
    """``gpc_params.h``: the single-precision design (with the constrained step's ``qp``
    array, when given), every constant exact."""
    p, na1, nb = int(prm[L.PRM_P]), int(prm[L.PRM_NA1]), int(prm[L.PRM_NB])
    out = [
        "/* gpc_params.h: generated by gpcemu codegen; do not edit. */",
        "#ifndef GPC_PARAMS_H",
        "#define GPC_PARAMS_H",
        "",
        f"#define GPC_P {p}            /* prediction horizon */",
        f"#define GPC_NA1 {na1}          /* measured outputs in the free response */",
        f"#define GPC_NB {nb}           /* past increments in the free response */",
        f"#define GPC_MODE {int(prm[L.PRM_MODE])}"
        "         /* 0 none, 1 current error, 2 integral */",
        "",
        "/* every constant the single the emulator holds (the float64 design rounded to",
        " * nearest, a subnormal one taken as +0), written exactly in hexadecimal */",
    ]
    clamp_only = () if qp is None else ("GPC_KC",)  # k . (W - F)
    out += [
        f"#define {name} {hex_float(prm[idx])}  /* {float(prm[idx]):.9g}: {what} */"
        for name, idx, what in SCALARS
        if name not in clamp_only
    ]
    if qp is None:
        out += ["", _array("gpc_k", prm[L.PRM_K : L.PRM_K + p], "gain row k, code per deg/s")]
    fs = np.array([prm[L.PRM_F + j * L.NA1_MAX : L.PRM_F + j * L.NA1_MAX + na1] for j in range(p)])
    out += ["", _array("gpc_F", fs, "free response on y(t)..y(t-na)", True)]
    if nb:
        hs = np.array([prm[L.PRM_H + j * L.NB_MAX : L.PRM_H + j * L.NB_MAX + nb] for j in range(p)])
        out += ["", _array("gpc_H", hs, "free response on du(t-1)..du(t-nb), deg/s per code", True)]
    return "\n".join([*out, "", *qp_params_f32(qp, p), "#endif", ""])


def ctrl_header_f32(prm: np.ndarray, qp: np.ndarray | None = None) -> str:
    """``gpc_ctrl.h``: the API, from its template."""
    qp_defines = qp_fields = ""
    if qp is not None:
        p = int(prm[L.PRM_P])
        qp_defines = (
            f"#define GPC_QP_ROWS {Q.GROUPS * p}  /* the constrained problem's rows: "
            "3 groups of p */\n"
        )
        qp_fields = (
            "    float qp_sp;     /* the set-point of the previous period: deg/s */\n"
            "    float qp_step;   /* set-point minus rate at its last change: deg/s */\n"
            "    float qp_y[GPC_QP_ROWS];  /* multipliers of the scaled rows */\n"
        )
    return string.Template(template("f32/gpc_ctrl.h")).substitute(
        qp_defines=qp_defines,
        qp_fields=qp_fields,
        n_ops=len(OPS_F32),
        nb_words=max(1, int(prm[L.PRM_NB])),
        na1=int(prm[L.PRM_NA1]),
        ops=", ".join(OPS_F32),
    )


STATIC_FILES_F32 = ("gpc_ctrl.c", "gpc_digest.h", "gpc_test_driver.c", "Makefile")


def generate_f32(prm: np.ndarray, qp: np.ndarray | None = None) -> dict[str, str]:
    """The C sources of the single-precision bundle for the parameter array ``prm``
    (float32, ``host_tools.design.pack.params_f32``) and, for the constrained step, its
    problem's ``qp``, by file name."""
    prm = np.asarray(prm, dtype=np.float32)
    if qp is not None and qp.size == 0:
        qp = None
    files = {"gpc_params.h": params_header_f32(prm, qp), "gpc_ctrl.h": ctrl_header_f32(prm, qp)}
    files.update({name: template(f"f32/{name}") for name in STATIC_FILES_F32})
    return files
