"""The float64 reference controller: the GPC step in double precision.

It is :func:`gpcemu_firmware.gpc_core.step_body` compiled on float64 arrays (the algorithm is
described there): the same text as the fixed-point firmware (:mod:`gpcemu_firmware.gpc_step`)
and the single-precision one (:mod:`gpcemu_firmware.gpc_step_f32`), with the same parameter
and state layout (:mod:`gpcemu_firmware.layout`), so that all plug into the same loop. The
parameter array is packed on the host (``gpcemu.core.design.pack``).

The constrained step (:func:`gpc_qp_step_f64`) replaces step 4's ``du`` by the first
move of the constrained problem (:mod:`gpcemu_firmware.qp_solve_float`); steps 1-3, 5 and 6 are
the same functions.
"""

from __future__ import annotations

import numpy as np

from gpcemu_firmware import layout as L
from gpcemu_firmware.gpc_core import step_read_shape
from gpcemu_firmware.jit import kernel_on_first_use
from gpcemu_firmware.qp_solve_float import qp_step_body_float


@kernel_on_first_use("float64(float64[::1], float64[::1], float64, float64)")
def gpc_step_f64(st, prm, rate_meas_dps, rate_ref_dps):
    """One control period in float64; returns the code (an integer value)."""
    return step_read_shape(st, prm, rate_meas_dps, rate_ref_dps)


@kernel_on_first_use(
    "float64(float64[::1], float64[::1], float64[::1], float64[::1], float64, float64)",
)
def gpc_qp_step_f64(st, prm, qs, qp, rate_meas_dps, rate_ref_dps):
    """One control period of the constrained controller in float64: the clamp step's
    arrays ``st``, ``prm`` and the problem's ``qs``, ``qp`` (:mod:`gpcemu_firmware.qp_layout`)."""
    return qp_step_body_float(st, prm, qs, qp, rate_meas_dps, rate_ref_dps)


def new_state() -> np.ndarray:
    """A zeroed reference state array."""
    return np.zeros(L.ST_SIZE)
