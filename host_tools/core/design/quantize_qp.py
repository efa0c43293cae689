"""Quantisation of the constrained step (:mod:`gpcemu_firmware.qp_solve`): its formats, its
constants, its shifts, the fixed point's gradient error and the certificate with it.

The signal formats come from the operating range ``controller.qp_range_dps`` (set-point
errors and steps within it) and the row errors it allows with the correction on top
(``QpDesign.row_error_dps``: a disturbance that jumps the rate, as the rocking start does,
makes a row error of up to ``max eps_j`` times the clamped correction scalar; sized for
the operating range alone, the unconstrained moves saturated there): the moves' QZ from
the largest unconstrained move and the code bounds, the multipliers' QD from their box,
``A' y``'s QV and the residuals' QR from those, each widened by ``firmware.range_margin``.
Each constant gets the largest fraction length that fits 32 bits
(:func:`gpcemu.core.design.quantize.frac_for`) and keeps its products' shifts in 0..62;
the step size is rounded down, so that it stays at most ``1/L`` and the certificate holds.

>>> from gpcemu.core.config import resolve
>>> from gpcemu.core.model import design, firmware_spec, qp_spec
>>> from gpcemu.core.design.quantize import quantize
>>> cfg = resolve(preset="proposed", flags={"controller.constraints": "qp"})
>>> d, fw = design(cfg), firmware_spec(cfg)
>>> qq = quantize_qp(d, fw, qp_spec(cfg), quantize(d, fw), 12)
>>> qq.formats["QZ"] <= qq.formats["QU"], qq.certificate["valid"]
(True, True)
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from gpcemu.core.design.gpc import GpcDesign
from gpcemu.core.design.qp import QpDesign, certificate, design_qp
from gpcemu.core.design.quantize import (
    DESIGN_KEYS,
    INT32_MAX,
    SHIFT_MAX,
    Quantized,
    QuantizeError,
    frac_for,
)
from gpcemu.core.design.spec import FirmwareSpec, QpSpec
from gpcemu_firmware import qp_layout as Q
from gpcemu_firmware.layout import P_MAX

KEYS = f"{DESIGN_KEYS}, controller.qp_range_dps, firmware.range_margin"


@dataclass
class QuantizedQp:
    """The constrained step's int32 parameter array and what made it."""

    prm: np.ndarray  # int32[QP_PRM_SIZE]
    design: QpDesign
    formats: dict[str, int]  # QE, QZ, QD, QV, QR, QU, QY
    fracs: dict[str, int]  # each constant's fraction length
    shifts: dict[str, int]
    ranges: dict[str, float]  # each signal's range, real units
    grad_err: float  # bound of the computed gradient's error (scaled units)
    certificate: dict

    def to_float(self, qs: np.ndarray) -> dict[str, np.ndarray]:
        """The problem's words of a fixed-point state in real units (the multipliers and
        their bounds scaled, as the float64 solver holds them)."""
        f = self.formats
        p = self.design.p
        words = qs.astype(np.float64)  # once: every int32 word is exact in a double

        def blk(at, q):
            return words[at : at + p] / 2.0**q

        def rows(at):
            block = words[at : at + Q.ROWS_MAX].reshape(Q.GROUPS, P_MAX)[:, :p]
            return block / 2.0 ** f["QD"]

        return {
            "rc": blk(Q.QS_RC, f["QE"]),
            "fc": blk(Q.QS_FC, f["QE"]),
            "zu": blk(Q.QS_ZU, f["QZ"]),
            "y": rows(Q.QS_Y),
            "ubh": rows(Q.QS_UBH),
            "ubl": rows(Q.QS_UBL),
            "th": rows(Q.QS_TH),
            "tl": rows(Q.QS_TL),
        }

    @property
    def step(self) -> float:
        """The step size the fixed point uses (rounded down from 1/L)."""
        return self.certificate["step"]


def _frac(name: str, values, offsets: tuple[int, ...], acc_terms: float = 1.0) -> int:
    """The largest fraction length for ``values`` that fits 32 bits, whose products stay
    below 2^62 for ``acc_terms`` terms of full-scale words, and whose shifts
    ``n + offset`` are within 0..62 for every offset."""
    v = float(np.max(np.abs(values))) if np.size(values) else 0.0
    n = min(frac_for(v), SHIFT_MAX - max(offsets))
    while v and v * 2.0**n * 2.0**31 * acc_terms >= 2.0**62:
        n -= 1
    if n + min(offsets) < 0:
        raise QuantizeError(
            f"constant {name} of the constrained step: its products would need a shift of "
            f"{n + min(offsets)} (allowed: 0 to {SHIFT_MAX}); the design does not quantise "
            f"({KEYS})"
        )
    return n


def _format(name: str, bound: float, margin: float) -> int:
    n = frac_for(margin * bound)
    if n < 0:
        raise QuantizeError(
            f"signal {name} of the constrained step, range +-{bound:.6g}, does not fit 32 "
            f"bits ({KEYS})"
        )
    return n


def quantize_qp(
    d: GpcDesign, fw: FirmwareSpec, qp: QpSpec, qz: Quantized, n_iter: int
) -> QuantizedQp:
    """Quantise the constrained step of design ``d`` (``qz``: the clamp step's
    quantisation) with ``n_iter`` iterations (the count ``gpcemu.core.qp_count.iterations``
    chooses, or the configured one)."""
    q = design_qp(d, fw, qp, n_iter)
    ranges = _ranges(q, fw.rate_fullscale_dps, fw.u_max_code, fw.du_max_code)
    formats, fr, sh = _formats(q, qz, ranges, fw.range_margin)
    prm, step_q = _pack(q, formats, fr, sh)
    step_used = step_q / 2.0 ** fr["step"]
    grad_err = _gradient_error(q, formats, fr, step_used, ranges)
    return QuantizedQp(
        prm.astype(np.int32),
        q,
        formats,
        fr,
        sh,
        ranges,
        grad_err,
        certificate(q, grad_err, step_used),
    )


def _ranges(q: QpDesign, fs: float, u_max: float, du_max: float) -> dict[str, float]:
    """Each signal's range, real units: the moves, the multipliers, ``A' y``, the scaled
    rows, the row errors and the corrected free response (``fs``: the gyro's full scale;
    the code and increment bounds in code)."""
    p = q.p
    R = q.range_dps
    E = q.row_error_dps  # |row error|: the range plus the correction
    corr = E - R
    s_in = np.r_[q.s_du, q.s_u]
    gs = q.G * q.s_y[:, None]
    ub_max = max(q.ub_hard, float(q.ub_soft.max()))
    zu_max = float(np.abs(q.Kf).sum(1).max()) * E
    z_range = 2.0 * max(zu_max + du_max, 2.0 * u_max + du_max)
    v_range = (
        float(
            (
                q.s_du * q.ub_hard
                + np.cumsum(q.s_u[::-1])[::-1] * q.ub_hard
                + (np.abs(gs) * q.ub_soft[:, None]).sum(0)
            ).max()
        )
        * 3.0
    )
    rate_far = 2.0 * (fs + R + corr) + (1.0 + q.pct) * R
    r_range = max(
        float(s_in.max()) * (p * z_range + 2.0 * u_max + du_max),
        float(np.abs(gs).sum(1).max()) * z_range + float(q.s_y.max()) * rate_far,
    )
    return {
        "z": z_range,
        "y": 3.0 * ub_max + q.step * r_range,
        "v": v_range,
        "az": r_range,
        "rc": 2.0 * E,
        "fc": fs + R + corr,
    }


def _formats(
    q: QpDesign, qz: Quantized, ranges: dict[str, float], margin: float
) -> tuple[dict[str, int], dict[str, int], dict[str, int]]:
    """``(formats, fracs, shifts)``: the signals' formats from their ranges (widened by
    ``margin``; the clamp step's QE, QY, QU as they are), each constant's fraction
    length, and every product's right shift (refused outside 0..62)."""
    p = q.p
    qe, qy, qu = qz.qe, qz.qy, qz.qu
    s_in = np.r_[q.s_du, q.s_u]
    gs = q.G * q.s_y[:, None]
    qzf = min(_format("z", ranges["z"], margin), qu)
    qd = _format("y", ranges["y"], margin)
    qv = _format("v", ranges["v"], margin)
    qr = _format("az", ranges["az"], margin)
    fr = {
        "eps": _frac("eps", q.eps, (qy - qe,)),
        "Kf": _frac("Kf", q.Kf, (qe - qzf,), p),
        "Hinv": _frac("Hinv", q.Hinv, (qv - qzf,), p),
        "S": _frac("S", s_in, (qzf - qr, qd - qv), p + 1),
        "GS": _frac("GS", gs, (qzf - qr, qd - qv), p),
        "S_y": _frac("S_y", q.s_y, (qe - qr,), 2),  # times a difference of two words
        "step": _frac("step", [q.step], (qr - qd,)),
        "beta": _frac("beta", [1.0], (0,), 2),
        "pct": _frac("pct", [max(q.pct, 1e-9)], (qy - qe,)),
    }
    sh = {
        "eps": fr["eps"] + qy - qe,
        "Kf": fr["Kf"] + qe - qzf,
        "Hinv": fr["Hinv"] + qv - qzf,
        "S.z": fr["S"] + qzf - qr,
        "S.y": fr["S"] + qd - qv,
        "GS.z": fr["GS"] + qzf - qr,
        "GS.y": fr["GS"] + qd - qv,
        "S_y": fr["S_y"] + qe - qr,
        "step": fr["step"] + qr - qd,
        "beta": fr["beta"],
        "pct": fr["pct"] + qy - qe,
        "z.u": qu - qzf,
        "y.e": qy - qe,
    }
    bad = [k for k, v in sh.items() if not 0 <= v <= (31 if k == "z.u" else SHIFT_MAX)]
    if bad:
        raise QuantizeError(
            f"shift {bad[0]} = {sh[bad[0]]} of the constrained step (allowed: 0 to "
            f"{SHIFT_MAX}); the design does not quantise ({KEYS})"
        )
    formats = {"QE": qe, "QZ": qzf, "QD": qd, "QV": qv, "QR": qr, "QU": qu, "QY": qy}
    return formats, fr, sh


_SHIFT_WORDS = (
    ("eps", Q.QP_SH_EPS),
    ("Kf", Q.QP_SH_KF),
    ("Hinv", Q.QP_SH_HI),
    ("S.z", Q.QP_SH_SZ),
    ("S.y", Q.QP_SH_SY),
    ("GS.z", Q.QP_SH_GSZ),
    ("GS.y", Q.QP_SH_GSY),
    ("S_y", Q.QP_SH_SM),
    ("step", Q.QP_SH_STEP),
    ("beta", Q.QP_SH_BETA),
    ("pct", Q.QP_SH_PCT),
    ("z.u", Q.QP_SH_ZU),
    ("z.u", Q.QP_SH_UZ),
    ("y.e", Q.QP_SH_YE),
)
"""Each shift's word in the parameter array (``z.u`` twice: the first move's left shift
into the code format, the code bounds' right shift into the moves')."""


def _pack(q: QpDesign, formats: dict, fr: dict, sh: dict) -> tuple[np.ndarray, int]:
    """The parameter array (int64, every word checked to fit 32 bits) and the step's
    word, rounded down so that the step stays at most ``1/L``."""
    p = q.p
    qe, qd = formats["QE"], formats["QD"]
    gs = q.G * q.s_y[:, None]

    def st(x, n):
        return np.round(np.asarray(x, dtype=float) * 2.0**n).astype(np.int64)

    prm = np.zeros(Q.QP_PRM_SIZE, dtype=np.int64)
    prm[Q.QP_N] = q.n_iter
    prm[Q.QP_ENV] = 1 if q.envelope else 0
    prm[Q.QP_PCT] = st(q.pct, fr["pct"])
    prm[Q.QP_RLIM] = st(q.rate_limit_dps, qe)
    if q.rate_limit_dps != 0 and prm[Q.QP_RLIM] == 0:  # 0 is "no bound" to the firmware
        raise QuantizeError(
            f"config key 'controller.rate_limit_dps' = {q.rate_limit_dps:g} quantises to 0, "
            f"which the firmware reads as no bound (allowed: 0, or more than "
            f"{2.0 ** -(qe + 1):.3g} deg/s, half its LSB)"
        )
    step_q = math.floor(q.step * 2.0 ** fr["step"])  # rounded down: at most 1/L
    prm[Q.QP_STEP] = step_q
    prm[Q.QP_UB_HARD] = st(q.ub_hard, qd)
    for key, idx in _SHIFT_WORDS:
        prm[idx] = sh[key]
    prm[Q.QP_SA : Q.QP_SA + p] = st(q.s_du, fr["S"])
    prm[Q.QP_SC : Q.QP_SC + p] = st(q.s_u, fr["S"])
    prm[Q.QP_SM : Q.QP_SM + p] = st(q.s_y, fr["S_y"])
    prm[Q.QP_EPS : Q.QP_EPS + p] = st(q.eps, fr["eps"])
    prm[Q.QP_UB_SOFT : Q.QP_UB_SOFT + p] = st(q.ub_soft, qd)
    prm[Q.QP_BETA : Q.QP_BETA + q.n_iter] = st(q.beta, fr["beta"])
    for i in range(p):
        prm[Q.QP_KF + i * P_MAX : Q.QP_KF + i * P_MAX + p] = st(q.Kf[i], fr["Kf"])
        prm[Q.QP_HINV + i * P_MAX : Q.QP_HINV + i * P_MAX + p] = st(q.Hinv[i], fr["Hinv"])
        prm[Q.QP_GS + i * P_MAX : Q.QP_GS + i * P_MAX + p] = st(gs[i], fr["GS"])
    wide = np.nonzero(np.abs(prm) > INT32_MAX)[0]
    if wide.size:
        raise QuantizeError(
            f"constrained-step parameter word {int(wide[0])} = {int(prm[wide[0]])} does not "
            f"fit 32 bits ({KEYS})"
        )
    return prm, step_q


def _gradient_error(q: QpDesign, f: dict, fr: dict, step: float, rng: dict) -> float:
    """A bound on the 2-norm of the error of each fixed-point gradient step against the
    exact one at the same point, scaled units: the constants' rounding times the ranges
    they multiply, half an LSB per rounding shift, carried through ``H^-1`` and ``A_s``;
    the rounding of the extrapolated point counts twice (its own and the gradient's
    change there, ``L`` times it); the roundings in QD are divided by the step."""
    p = q.p
    lz, ld, lv, lr = (2.0 ** -f[k] for k in ("QZ", "QD", "QV", "QR"))
    ds = 2.0 ** -(fr["S"] + 1)
    dgs = 2.0 ** -(fr["GS"] + 1)
    y_box = 2.0 * max(q.ub_hard, float(q.ub_soft.max()))  # the extrapolated point's range
    dv = (ds * (p + 1) + dgs * p) * y_box + lv
    dhi = 2.0 ** -(fr["Hinv"] + 1)
    dkf = 2.0 ** -(fr["Kf"] + 1)
    hinv_row = float(np.abs(q.Hinv).sum(1).max())
    dz = dkf * p * rng["rc"] + 2.0 ** -(f["QE"] + 1) * float(np.abs(q.Kf).sum(1).max())
    dz += 2 * lz + hinv_row * dv + dhi * p * rng["v"]
    gs_row = float(np.abs(q.G * q.s_y[:, None]).sum(1).max())
    a_row = max(float(np.abs(np.r_[q.s_du, q.s_u]).max()) * p, gs_row)
    daz = a_row * dz + (ds + dgs) * p * rng["z"] + lr
    dbound = 2.0 ** -(fr["S_y"] + 1) * 2 * rng["fc"] + lr + ld / step  # thresholds
    rows = Q.GROUPS * p
    per_row = daz + dbound + (ld / 2.0) / step + (ld / 2.0) * (q.lipschitz + 1.0 / step)
    return math.sqrt(rows) * per_row
