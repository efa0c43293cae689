"""What the C handoff takes from each arithmetic, as data: one :class:`CArithmetic` per
number type the C is generated for, and :class:`CDesign`, one design in one of them.

Everything the Q-format and the single-precision bundles do differently is here or in the
functions named here: the primitives header (``templates/gpc_arith_q.h`` or
``gpc_arith_f32.h``, the bundle's ``gpc_arith.h``), the operation classes its
instrumented build counts, the compiler flags, the MISRA deviations, the F28335 kit's
view, whether the state has a saturation count of 32-bit words. The code generator
(:mod:`gpcemu.handoff.codegen`), the host build (:mod:`gpcemu.handoff.cbuild`), the
vectors (:mod:`gpcemu.handoff.vectors`) and the bundle (:mod:`gpcemu.handoff.bundle`) are
written once over it.

>>> ARITHMETICS["float32"].header, ARITHMETICS["fixed"].has_ovf
('gpc_arith_f32.h', True)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gpcemu.core.config import Config
from gpcemu.core.design.dsp_cost import OPS
from gpcemu.core.design.fpu_cost import OPS_F32
from gpcemu.core.design.quantize import Quantized
from gpcemu.core.design.quantize_qp import QuantizedQp
from gpcemu.core.plan import plan, plan_fixed
from gpcemu.handoff import kit, misra
from gpcemu_firmware import layout as L


@dataclass(frozen=True)
class CArithmetic:
    """One arithmetic of the generated C."""

    name: str
    """``sim.controller``: "fixed" (Q-format int32) or "float32" (the C28x FPU)."""
    header: str
    """Its primitives in ``templates/``: the bundle's ``gpc_arith.h``."""
    ops: tuple[str, ...]
    """The operation classes its instrumented build (``-DGPC_COUNT_OPS``) counts."""
    cflags: tuple[str, ...]
    """The compiler flags its C needs beyond the strict set."""
    deviations: tuple[misra.Deviation, ...]
    """The MISRA C:2012 deviations its bundle takes."""
    kit: kit.KitArithmetic
    """What the F28335 kit's text takes from it."""
    has_ovf: bool
    """The state counts 32-bit saturations (``ovf_count``): the integer step only."""

    @property
    def single(self) -> bool:
        """Rates and state words are floats (they cross to and from C as bit patterns)."""
        return self.name == "float32"


ARITHMETICS = {
    "fixed": CArithmetic(
        "fixed", "gpc_arith_q.h", OPS, (), misra.DEVIATIONS, kit.ARITHMETICS["fixed"], True
    ),
    "float32": CArithmetic(
        "float32",
        "gpc_arith_f32.h",
        OPS_F32,
        ("-Wdouble-promotion", "-Wfloat-conversion", "-ffp-contract=off"),
        misra.DEVIATIONS_F32,
        kit.ARITHMETICS["float32"],
        False,
    ),
}
"""The arithmetics the C is generated for, by ``sim.controller`` name."""


@dataclass(frozen=True, eq=False)
class CDesign:
    """One design as the handoff takes it: its arithmetic, the step's parameter array
    (int32 words or singles) and the constrained problem's (None: the clamp step), and for
    the Q format the quantisation that made them (its formats go in the comments)."""

    arithmetic: CArithmetic
    prm: np.ndarray
    qp: np.ndarray | None = None
    qz: Quantized | None = None
    qq: QuantizedQp | None = None

    @classmethod
    def fixed(cls, qz: Quantized, qq: QuantizedQp | None = None) -> CDesign:
        """The Q-format design of a quantisation (constrained: ``qq``)."""
        return cls(ARITHMETICS["fixed"], qz.prm, qq.prm if qq is not None else None, qz, qq)

    @classmethod
    def single(cls, prm32: np.ndarray, qp32: np.ndarray | None = None) -> CDesign:
        """The single-precision design of a float32 parameter array (constrained: its
        problem's ``qp32``)."""
        return cls(ARITHMETICS["float32"], np.asarray(prm32, np.float32), qp32)

    @property
    def na1(self) -> int:
        return int(self.prm[L.PRM_NA1])

    @property
    def nb(self) -> int:
        return int(self.prm[L.PRM_NB])

    @property
    def qp_p(self) -> int:
        """The constrained step's horizon, 0 for the clamp step."""
        return int(self.prm[L.PRM_P]) if self.qp is not None else 0


def c_design(cfg: Config) -> CDesign:
    """The design of ``cfg`` in its arithmetic (``sim.controller``: "float32" is the
    single-precision C, anything else the Q-format C)."""
    if cfg.sim.controller == "float32":
        ctrl = plan(cfg).controller()
        return CDesign.single(ctrl.prm, ctrl.qp)
    return CDesign.fixed(*plan_fixed(cfg).q_format())
