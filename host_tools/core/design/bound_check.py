"""The firmwares against the float64 reference, one step at a time from the same state.

Every period the reference starts from the firmware's state (dequantised) and gets the
same quantised inputs, so the difference is that of one step: what
``gpcemu.core.design.quantize.error_bound`` bounds. Half the steps follow a trajectory
from rest (servo-sized, full-scale and near-zero inputs: the typical case); the other
half start from states drawn adversarially (:func:`adversarial_states`: every entry at
or just inside its limit, at zero, or a coarse dyadic fraction of the limit, where
products land on rounding ties), so the worst printed is searched for, not met by chance.
"""

from __future__ import annotations

import numpy as np

from gpcemu.core.design.float32_bound import running_bound
from gpcemu.core.design.pack import params_f32
from gpcemu.core.design.quantize import Quantized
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


def _extreme(rng: np.random.Generator, limit: float, n: int) -> np.ndarray:
    """``n`` values within ``[-limit, limit]``: each the limit, just inside it (one part in
    2^20), zero, a coarse dyadic fraction ``k / 16`` of it, or uniform, of either sign."""
    kind = rng.integers(0, 5, n)
    sign = rng.choice([-1.0, 1.0], n)
    v = np.select(
        [kind == 0, kind == 1, kind == 2, kind == 3],
        [np.ones(n), np.full(n, 1.0 - 2.0**-20), np.zeros(n), rng.integers(0, 17, n) / 16.0],
        rng.uniform(0.0, 1.0, n),
    )
    return sign * v * limit


def adversarial_states(fprm: np.ndarray, n: int, seed: int):
    """``(states, y, sp)``: ``n`` reference states (deg/s, code; rows) and inputs, every
    entry drawn by :func:`_extreme` within the range the design allows it: rates and the
    prediction within the rate bound, increments within ``du_max``, the code within
    ``u_max``, the errors and the correction within ``e_max``."""
    rng = np.random.default_rng([seed, 0xADE])
    rate, e = fprm[L.PRM_RATE_MAX], fprm[L.PRM_E_MAX]
    limits = np.zeros(L.ST_SIZE)
    limits[L.ST_YH : L.ST_YH + L.NA1_MAX] = rate
    limits[L.ST_DUH : L.ST_DUH + L.NB_MAX] = fprm[L.PRM_DU_MAX]
    limits[L.ST_U] = fprm[L.PRM_U_MAX]
    limits[[L.ST_E, L.ST_ERR, L.ST_CORR]] = e
    limits[L.ST_PRED] = rate
    states = np.stack([_extreme(rng, lim, n) for lim in limits], axis=1)
    return states, _extreme(rng, rate, n), _extreme(rng, rate, n)


ADVERSARIAL_SHARE = 0.5
"""The share of a check's steps that start from :func:`adversarial_states`."""


def observed_error(
    fprm: np.ndarray, qz: Quantized, n: int, seed: int = 0, share: float = ADVERSARIAL_SHARE
) -> dict[str, float]:
    """Largest per-step difference over ``n`` steps (a ``share`` of them from
    :func:`adversarial_states`, the rest on a trajectory), the Q-format words ``qz``
    against the float64 reference's parameters ``fprm`` of the same design: internal code
    and written code; ``adversarial_code`` the largest of the adversarial steps alone."""
    n_adv = int(n * share)
    y, sp = check_inputs(n - n_adv, seed)
    yq, spq = qz.rate_to_q(y), qz.rate_to_q(sp)
    qst = np.zeros(L.ST_SIZE, dtype=np.int32)
    worst_u = worst_code = 0.0
    scale_y, scale_u = 2.0**qz.qy, 2.0**qz.qu

    def one(qst, a, b):
        fst = qz.state_to_float(qst)
        code_f = gpc_step_f64(fst, fprm, a / scale_y, b / scale_y)
        code_q = gpc_step(qst, qz.prm, a, b)
        return abs(qst[L.ST_U] / scale_u - fst[L.ST_U]), abs(code_q - code_f)

    for a, b in zip(yq.tolist(), spq.tolist()):
        du, dc = one(qst, a, b)
        worst_u, worst_code = max(worst_u, du), max(worst_code, dc)
    states, ya, spa = adversarial_states(fprm, n_adv, seed)
    adv = 0.0
    for st, a, b in zip(states, qz.rate_to_q(ya).tolist(), qz.rate_to_q(spa).tolist()):
        du, dc = one(qz.state_to_q(st), a, b)
        worst_u, worst_code, adv = max(worst_u, du), max(worst_code, dc), max(adv, dc)
    return {"steps": n, "u_code": worst_u, "code": worst_code, "adversarial_code": adv}


def observed_f32_error(
    fprm: np.ndarray, n: int, seed: int = 0, share: float = ADVERSARIAL_SHARE
) -> dict[str, float]:
    """:func:`observed_error` for the single-precision firmware of the float64 reference's
    parameters ``fprm`` (each rounded to single): the float64 reference starts every
    period from its state and gets the same inputs (rounded to single);
    ``worst_of_running`` is the largest ratio of a step's difference to its running
    bound (``gpcemu.core.design.float32_bound.running_bound``)."""
    sprm = params_f32(fprm)
    n_adv = int(n * share)
    y, sp = check_inputs(n - n_adv, seed)
    worst = {"u_code": 0.0, "code": 0.0, "worst_of_running": 0.0, "adversarial_code": 0.0}

    def one(sst, a, b, adversarial):
        fst = sst.astype(np.float64)
        bound = running_bound(fst, fprm, a, b)
        code_f = gpc_step_f64(fst, fprm, a, b)
        code_s = gpc_step_f32(sst, sprm, np.float32(a), np.float32(b))
        diff = abs(float(sst[L.ST_U]) - fst[L.ST_U])
        dc = abs(float(code_s) - code_f)
        worst["u_code"] = max(worst["u_code"], diff)
        worst["code"] = max(worst["code"], dc)
        if adversarial:
            worst["adversarial_code"] = max(worst["adversarial_code"], dc)
        r = diff / bound if bound > 0 else (0.0 if diff == 0 else np.inf)
        worst["worst_of_running"] = max(worst["worst_of_running"], r)

    sst = np.zeros(L.ST_SIZE, dtype=np.float32)
    for a, b in zip(y.astype(np.float32).tolist(), sp.astype(np.float32).tolist()):
        one(sst, a, b, False)
    states, ya, spa = adversarial_states(fprm, n_adv, seed)
    states32 = states.astype(np.float32)
    states32[:, [L.ST_SAT]] = 0.0
    for st, a, b in zip(states32, ya.astype(np.float32).tolist(), spa.astype(np.float32).tolist()):
        one(st.copy(), a, b, True)
    return {"steps": n, **worst}
