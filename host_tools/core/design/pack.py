"""A design laid out as the float64 reference's parameter array (:mod:`gpcemu_firmware.layout`).

>>> from gpcemu.core.config import resolve
>>> from gpcemu.core.model import design
>>> prm = pack_params(design(resolve()), 12000.0, 12000.0, 100.0, 1000.0)
>>> int(prm[L.PRM_P]), int(prm[L.PRM_MODE]) == L.MODE_INTEGRAL
(6, True)
"""

from __future__ import annotations

import numpy as np

from gpcemu.core.design.gpc import GpcDesign
from gpcemu.core.design.spec import FirmwareSpec
from gpcemu_firmware import layout as L

MODE_OF = {
    "none": L.MODE_NONE,
    "current": L.MODE_ERROR,
    "weighted": L.MODE_ERROR,
    "integral": L.MODE_INTEGRAL,
}
"""The firmware's correction source for each correction mode of the design."""


def pack_params(
    d: GpcDesign,
    u_max_code: float,
    du_max_code: float,
    e_max_dps: float,
    rate_max_dps: float,
    error_reference: str = "corrected",
) -> np.ndarray:
    """The reference's float64 parameter array for design ``d``.

    With ``error_reference = "model"`` the one-step prediction omits the correction
    (the prediction error is then measured against the model alone).
    """
    prm = np.zeros(L.PRM_SIZE)
    prm[L.PRM_P], prm[L.PRM_NA1], prm[L.PRM_NB] = d.p, d.na1, d.nb
    prm[L.PRM_MODE] = MODE_OF[d.correction]
    prm[L.PRM_ALPHA], prm[L.PRM_OMA] = d.alpha, 1.0 - d.alpha
    prm[L.PRM_KC] = d.kc
    prm[L.PRM_C1] = d.c1 if error_reference == "corrected" else 0.0
    prm[L.PRM_G1] = d.g[0]
    prm[L.PRM_DU_MAX], prm[L.PRM_U_MAX] = du_max_code, u_max_code
    prm[L.PRM_E_MAX], prm[L.PRM_RATE_MAX] = e_max_dps, rate_max_dps
    prm[L.PRM_K : L.PRM_K + d.p] = d.k
    for j in range(d.p):
        prm[L.PRM_F + j * L.NA1_MAX : L.PRM_F + j * L.NA1_MAX + d.na1] = d.F[j]
        prm[L.PRM_H + j * L.NB_MAX : L.PRM_H + j * L.NB_MAX + d.nb] = d.H[j]
    return prm


def reference_of(d: GpcDesign, fw: FirmwareSpec) -> np.ndarray:
    """The float64 reference's parameter array of design ``d`` for the firmware ``fw``."""
    return pack_params(
        d,
        fw.u_max_code,
        fw.du_max_code,
        fw.error_limit_dps,
        fw.rate_fullscale_dps,
        fw.error_reference,
    )


def params_f32(prm: np.ndarray) -> np.ndarray:
    """The single-precision firmware's parameter array: the float64 reference's
    (:func:`pack_params`), each word rounded to the nearest single, a subnormal one
    flushed to +0 (what the C28x FPU reads it as).

    >>> params_f32(np.array([0.1, 1e-40, -3.0])).tolist()
    [0.10000000149011612, 0.0, -3.0]
    """
    out = np.asarray(prm, dtype=np.float64).astype(np.float32)
    out[np.abs(out) < np.float32(2.0**-126)] = np.float32(0.0)
    return out
