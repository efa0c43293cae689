"""The firmwares against the float64 reference, one step at a time from the same state.

Every period the reference starts from the firmware's state (dequantised) and gets the
same quantised inputs, so the difference is that of one step: what
``gpcemu.core.design.quantize.error_bound`` bounds.
"""

from __future__ import annotations

import numpy as np

from gpcemu.core.design.float32_bound import running_bound
from gpcemu.core.design.model import reference_params
from gpcemu.core.design.pack import params_f32
from gpcemu.core.design.quantize import Quantized
from gpcemu.core.schema import Config
from gpcemu_firmware import layout as L
from gpcemu_firmware.gpc_step import gpc_step
from gpcemu_firmware.gpc_step_f32 import gpc_step_f32
from gpcemu_firmware.gpc_step_f64 import gpc_step_f64


def check_inputs(n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Measured rates and set-points (deg/s): servo-sized, full-scale, and near zero."""
    rng = np.random.default_rng(seed)
    q = n // 4
    y = np.concatenate(
        [rng.normal(0, 5, 2 * q), rng.uniform(-1000, 1000, q), rng.normal(0, 0.05, n - 3 * q)]
    )
    sp = np.concatenate(
        [rng.choice([0.0, 5.0, -5.0], 2 * q), rng.uniform(-1000, 1000, q), np.zeros(n - 3 * q)]
    )
    return y, sp


CHECK_STEPS_MAX = 10_000_000
"""The most steps a firmware-against-reference check runs (``quantize --check-steps``,
``api.firmware_against_reference``): seconds to a minute of stepping."""


def observed_error(cfg: Config, qz: Quantized, n: int, seed: int = 0) -> dict[str, float]:
    """Largest per-step difference over ``n`` steps: internal code and written code."""
    fprm = reference_params(cfg)
    y, sp = check_inputs(n, seed)
    yq, spq = qz.rate_to_q(y), qz.rate_to_q(sp)
    qst = np.zeros(L.ST_SIZE, dtype=np.int32)
    worst_u = worst_code = 0.0
    scale_y, scale_u = 2.0**qz.qy, 2.0**qz.qu
    for a, b in zip(yq.tolist(), spq.tolist()):
        fst = qz.state_to_float(qst)
        code_f = gpc_step_f64(fst, fprm, a / scale_y, b / scale_y)
        code_q = gpc_step(qst, qz.prm, a, b)
        worst_u = max(worst_u, abs(qst[L.ST_U] / scale_u - fst[L.ST_U]))
        worst_code = max(worst_code, abs(code_q - code_f))
    return {"steps": n, "u_code": worst_u, "code": worst_code}


def observed_f32_error(cfg: Config, n: int, seed: int = 0) -> dict[str, float]:
    """:func:`observed_error` for the single-precision firmware: the float64 reference
    starts every period from its state and gets the same inputs (rounded to single);
    ``worst_of_running`` is the largest ratio of a step's difference to its running
    bound (``gpcemu.core.design.float32_bound.running_bound``)."""
    fprm = reference_params(cfg)
    sprm = params_f32(fprm)
    y, sp = check_inputs(n, seed)
    sst = np.zeros(L.ST_SIZE, dtype=np.float32)
    worst_u = worst_code = ratio = 0.0
    for a, b in zip(y.astype(np.float32).tolist(), sp.astype(np.float32).tolist()):
        fst = sst.astype(np.float64)
        bound = running_bound(fst, fprm, a, b)
        code_f = gpc_step_f64(fst, fprm, a, b)
        code_s = gpc_step_f32(sst, sprm, np.float32(a), np.float32(b))
        diff = abs(float(sst[L.ST_U]) - fst[L.ST_U])
        worst_u = max(worst_u, diff)
        worst_code = max(worst_code, abs(float(code_s) - code_f))
        ratio = max(ratio, diff / bound if bound > 0 else (0.0 if diff == 0 else np.inf))
    return {"steps": n, "u_code": worst_u, "code": worst_code, "worst_of_running": ratio}
