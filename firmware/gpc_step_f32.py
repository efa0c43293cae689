"""The GPC step on the F28335's FPU: IEEE single precision with the C28x FPU's
semantics (:mod:`gpcemu_firmware.arith`: round to nearest even, every subnormal result
flushed to +0, no fused multiply-add, no division; the code converted to nearest even
as F32TOI16R does).

It is :func:`gpcemu_firmware.gpc_core.step_body` compiled on float32 arrays: the layout is
:mod:`gpcemu_firmware.layout`'s, the parameters are the float64 reference's rounded to single
(``gpcemu.core.design.pack``), the shifts are zero. ``tests/firmware/test_gpc_step_ir.py``
proves from the compiled code that it uses single precision only, allocates nothing and
takes no reference count.
"""

from __future__ import annotations

import numpy as np

from gpcemu_firmware import layout as L
from gpcemu_firmware.gpc_core import step_read_shape
from gpcemu_firmware.jit import kernel_on_first_use
from gpcemu_firmware.qp_solve_float import qp_step_body_float

STEP_SIGNATURE_F32 = "float32(float32[::1], float32[::1], float32, float32)"


@kernel_on_first_use(STEP_SIGNATURE_F32)
def gpc_step_f32(st, prm, rate_meas_dps, rate_ref_dps):
    """One control period in single precision: rates in deg/s; returns the code (an
    integer value). The shape is read from ``prm``."""
    return step_read_shape(st, prm, rate_meas_dps, rate_ref_dps)


def new_state_f32() -> np.ndarray:
    """A zeroed single-precision state array."""
    return np.zeros(L.ST_SIZE, dtype=np.float32)


QP_STEP_SIGNATURE_F32 = (
    "float32(float32[::1], float32[::1], float32[::1], float32[::1], float32, float32)"
)


@kernel_on_first_use(QP_STEP_SIGNATURE_F32)
def gpc_qp_step_f32(st, prm, qs, qp, rate_meas_dps, rate_ref_dps):
    """One control period of the constrained controller in single precision: the clamp
    step's arrays ``st``, ``prm`` and the problem's ``qs``, ``qp``
    (:mod:`gpcemu_firmware.qp_layout`), all float32; the solver is
    :mod:`gpcemu_firmware.qp_solve_float`."""
    return qp_step_body_float(st, prm, qs, qp, rate_meas_dps, rate_ref_dps)
