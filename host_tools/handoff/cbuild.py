"""The generated C compiled by the host's gcc and loaded through ctypes.

``build(d)`` writes the bundle's C of a design (:class:`gpcemu.handoff.arithmetic.CDesign`,
either arithmetic) and the SIL harness (``templates/gpc_sil.c``) into a folder, compiles
them with the strict flags and the arithmetic's own into a shared library and returns a
:class:`CStep`: the C step callable from Python and, as a ctypes function, from the
compiled loops (software in the loop, ``gpcemu.handoff.sil``). Rates and state words
cross as int32 words (a float's bit pattern).
"""

from __future__ import annotations

import ctypes
import os
import shutil
import subprocess
from dataclasses import dataclass

import numpy as np

from gpcemu.handoff.arithmetic import CArithmetic, CDesign
from gpcemu.handoff.codegen import generate, template
from gpcemu.output.errors import ToolError
from gpcemu.output.workdir import work_folder
from gpcemu_firmware import layout as L
from gpcemu_firmware import qp_layout as Q
from gpcemu_firmware.layout import P_MAX

STRICT = ["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-O2"]


class BuildError(ToolError):
    """The C compiler refused the generated code (message has its output)."""


def write_sources(d: CDesign, folder: str) -> None:
    """The bundle's C of the design ``d`` and the SIL harness, into ``folder``."""
    _write({**generate(d), "gpc_sil.c": template("gpc_sil.c")}, folder)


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


def state_map(na1: int, nb: int, qp_p: int = 0, ovf: bool = True) -> np.ndarray:
    """For each C state word, its index in the firmware layout (-1: padding); with the
    constrained step (``qp_p`` its horizon), its problem state's words follow, at
    ``L.ST_SIZE + `` their index in :mod:`gpcemu_firmware.qp_layout` (the firmware's state and
    problem state side by side). ``ovf``: the state counts 32-bit saturations (the
    Q-format step; the single-precision one has no such word)."""
    m = [L.ST_YH + i for i in range(na1)]
    m += [L.ST_DUH + i for i in range(nb)] + ([-1] if nb == 0 else [])
    m += [L.ST_U, L.ST_E, L.ST_ERR, L.ST_PRED, L.ST_CORR, L.ST_SAT]
    m += [L.ST_OVF] if ovf else []
    if qp_p:
        m += [L.ST_SIZE + Q.QS_SP, L.ST_SIZE + Q.QS_STEP]
        m += [L.ST_SIZE + Q.QS_Y + g * P_MAX + i for g in range(Q.GROUPS) for i in range(qp_p)]
    return np.array(m, dtype=np.int64)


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
    arithmetic: CArithmetic
    na1: int
    nb: int
    qp_p: int = 0  # the constrained step's horizon, 0 for the clamp step

    @property
    def single(self) -> bool:
        """The single-precision step: rates and state words as bit patterns."""
        return self.arithmetic.single

    def state_map(self) -> np.ndarray:
        """Each C state word's index in the firmware layout (:func:`state_map`)."""
        return state_map(self.na1, self.nb, self.qp_p, self.arithmetic.has_ovf)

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
        ops = self.arithmetic.ops
        out = (ctypes.c_uint32 * len(ops))()
        self.lib.gpc_counts(out, ctypes.c_int32(1 if reset else 0))
        return dict(zip(ops, (int(v) for v in out)))


def build(d: CDesign, folder: str | None = None, extra: tuple[str, ...] = ()) -> CStep:
    """Generate, compile and load the C step of the design ``d`` (its arithmetic's flags
    added, as its bundle's Makefile adds them), in ``folder`` (kept) or a temporary one
    (removed once the library is loaded)."""
    with work_folder(folder, "gpcemu-sil-") as w:
        write_sources(d, str(w))
        lib = ctypes.CDLL(compile_library(str(w), extra=(*d.arithmetic.cflags, *extra)))
    return CStep(lib, d.arithmetic, d.na1, d.nb, d.qp_p)
