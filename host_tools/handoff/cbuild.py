"""The generated C compiled by the host's gcc and loaded through ctypes.

``build(qz)`` writes the bundle's C and the SIL harness (``templates/gpc_sil.c``) into
a folder, compiles them with the strict flags into a shared library and returns a
:class:`CStep`: the C step callable from Python and, as a ctypes function, from the
compiled loops (software in the loop, ``gpcemu.handoff.sil``).
"""

from __future__ import annotations

import ctypes
import os
import shutil
import subprocess
from dataclasses import dataclass

import numpy as np

from gpcemu.core.design.fpu_cost import OPS_F32
from gpcemu.core.design.quantize import Quantized
from gpcemu.core.design.quantize_qp import QuantizedQp
from gpcemu.handoff.codegen import FLOAT_CFLAGS, OPS, generate, template
from gpcemu.handoff.codegen_f32 import generate_f32
from gpcemu.output.errors import ToolError
from gpcemu.output.workdir import work_folder
from gpcemu_firmware import layout as L
from gpcemu_firmware import qp_layout as Q
from gpcemu_firmware.layout import P_MAX

STRICT = ["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-O2"]
FLOAT_FLAGS = FLOAT_CFLAGS
"""The single-precision step's further flags (its bundle's Makefile has them)."""


class BuildError(ToolError):
    """The C compiler refused the generated code (message has its output)."""


def write_sources(qz: Quantized, folder: str, qq: QuantizedQp | None = None) -> None:
    """The bundle's C and the SIL harness, into ``folder``."""
    _write({**generate(qz, qq), "gpc_sil.c": template("gpc_sil.c")}, folder)


def _write(files: dict[str, str], folder: str) -> None:
    for name, text in files.items():
        with open(os.path.join(folder, name), "w") as fh:
            fh.write(text)


def compile_library(folder: str, name: str = "libgpc.so", extra: tuple[str, ...] = ()) -> str:
    """Compile ``gpc_ctrl.c`` + the harness into a shared library with the strict flags."""
    out = os.path.join(folder, name)
    if shutil.which("gcc") is None:
        raise BuildError("gcc not found: the C handoff is built and checked with it (install gcc)")
    cmd = [
        "gcc",
        *STRICT,
        *extra,
        "-shared",
        "-fPIC",
        "-o",
        out,
        os.path.join(folder, "gpc_ctrl.c"),
        os.path.join(folder, "gpc_sil.c"),
    ]
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        raise BuildError(f"{' '.join(cmd)}\n{r.stderr}")
    return out


def state_map(na1: int, nb: int, qp_p: int = 0) -> np.ndarray:
    """For each C state word, its index in the firmware layout (-1: padding); with the
    constrained step (``qp_p`` its horizon), its problem state's words follow, at
    ``L.ST_SIZE + `` their index in :mod:`gpcemu_firmware.qp_layout` (the firmware's state and
    problem state side by side)."""
    m = [L.ST_YH + i for i in range(na1)]
    m += [L.ST_DUH + i for i in range(nb)] + ([-1] if nb == 0 else [])
    m += [L.ST_U, L.ST_E, L.ST_ERR, L.ST_PRED, L.ST_CORR, L.ST_SAT, L.ST_OVF]
    if qp_p:
        m += [L.ST_SIZE + Q.QS_SP, L.ST_SIZE + Q.QS_STEP]
        m += [L.ST_SIZE + Q.QS_Y + g * P_MAX + i for g in range(Q.GROUPS) for i in range(qp_p)]
    return np.array(m, dtype=np.int64)


def state_map_f32(na1: int, nb: int, qp_p: int = 0) -> np.ndarray:
    """:func:`state_map` for the single-precision C ``gpc_state_t``: the same words but
    the overflow count, which the float step has not."""
    m = state_map(na1, nb, qp_p)
    return m[m != L.ST_OVF]


def c_state_as_layout(cst: np.ndarray, na1: int, nb: int, qp_p: int = 0) -> np.ndarray:
    """The C struct's words in the firmware layout (gpcemu_firmware.layout ST_*, then with the
    constrained step gpcemu_firmware.qp_layout QS_*)."""
    st = np.zeros(L.ST_SIZE + (Q.QS_SIZE if qp_p else 0), dtype=np.int32)
    for word, idx in enumerate(state_map(na1, nb, qp_p)):
        if idx >= 0:
            st[idx] = cst[word]
    return st


@dataclass
class CStep:
    """The compiled generated step, through ctypes."""

    lib: ctypes.CDLL
    na1: int
    nb: int
    qp_p: int = 0  # the constrained step's horizon, 0 for the clamp step
    single: bool = False  # the single-precision step: rates as bit patterns

    def state_map(self) -> np.ndarray:
        """Each C state word's index in the firmware layout (:func:`state_map`)."""
        if self.single:
            return state_map_f32(self.na1, self.nb, self.qp_p)
        return state_map(self.na1, self.nb, self.qp_p)

    @property
    def step(self):
        f = self.lib.gpc_step_words  # gpc_sil.c: the rates as int32 words (bit patterns)
        f.argtypes = [ctypes.c_void_p, ctypes.c_int32, ctypes.c_int32]
        f.restype = ctypes.c_int32
        return f

    def sil_tuple(self, mismatches: np.ndarray) -> tuple:
        """``(c_step, fresh C state, state map, mismatches)`` for the SIL loops."""
        return (self.step, self.new_state(), self.state_map(), mismatches)

    def new_state(self) -> np.ndarray:
        """A zeroed C state struct, as int32 words (every field is 4 bytes)."""
        size = self.lib.gpc_state_size
        size.restype = ctypes.c_size_t
        words = size() // 4
        layout = self.state_map().size
        if words != layout:
            raise BuildError(f"gpc_state_t has {words} words, not the layout's {layout}")
        return np.zeros(words, dtype=np.int32)

    def run(
        self, cst: np.ndarray, meas: np.ndarray, ref: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """``gpc_step`` over arrays of inputs; returns (codes, one-step predictions)
        (single precision: inputs and predictions as bit patterns)."""
        n = meas.size
        code, pred = np.zeros(n, np.int32), np.zeros(n, np.int32)
        ptr = ctypes.POINTER(ctypes.c_int32)
        f = self.lib.gpc_run
        f.argtypes = [ctypes.c_void_p, ptr, ptr, ptr, ptr, ctypes.c_int32]
        f(
            cst.ctypes.data,
            *(
                np.ascontiguousarray(a, np.int32).ctypes.data_as(ptr)
                for a in (meas, ref, code, pred)
            ),
            n,
        )
        return code, pred

    def counts(self, reset: bool = True) -> dict[str, int]:
        """Operation counts of an instrumented build (``-DGPC_COUNT_OPS``)."""
        ops = OPS_F32 if self.single else OPS
        out = (ctypes.c_uint32 * len(ops))()
        self.lib.gpc_counts(out, ctypes.c_int32(1 if reset else 0))
        return dict(zip(ops, (int(v) for v in out)))


def build(
    qz: Quantized,
    folder: str | None = None,
    extra: tuple[str, ...] = (),
    qq: QuantizedQp | None = None,
) -> CStep:
    """Generate, compile and load the C step of ``qz`` (constrained: ``qq``), in
    ``folder`` (kept) or a temporary one (removed once the library is loaded)."""
    with work_folder(folder, "gpcemu-sil-") as w:
        write_sources(qz, str(w), qq)
        lib = ctypes.CDLL(compile_library(str(w), extra=extra))
    qp_p = qq.design.p if qq is not None else 0
    return CStep(lib, int(qz.prm[L.PRM_NA1]), int(qz.prm[L.PRM_NB]), qp_p)


def build_f32(
    prm32: np.ndarray,
    folder: str | None = None,
    extra: tuple[str, ...] = (),
    qp32: np.ndarray | None = None,
) -> CStep:
    """Generate, compile and load the single-precision C step of ``prm32`` (constrained:
    its problem's ``qp32``), with the float flags of its Makefile; ``folder`` as for
    :func:`build`."""
    with work_folder(folder, "gpcemu-sil32-") as w:
        _write({**generate_f32(prm32, qp32), "gpc_sil.c": template("gpc_sil.c")}, str(w))
        lib = ctypes.CDLL(compile_library(str(w), extra=(*FLOAT_FLAGS, *extra)))
    qp_p = int(prm32[L.PRM_P]) if qp32 is not None else 0
    return CStep(lib, int(prm32[L.PRM_NA1]), int(prm32[L.PRM_NB]), qp_p, True)
