"""Quantisation of a design to the firmware's Q formats, with its range analysis.

Signals (worst-case bounds from the design, widened by ``firmware.range_margin``):

* the rate format QY holds the measured rate, the set-point, the softened reference,
  the first row of the free response, the one-step prediction, e and E: the largest
  fraction length for which the widest of their bounds still fits 32 bits;
* the row-error format QE holds the row errors ``w_j - f_j`` that multiply ``k``;
  their worst case (a free response from a full-scale history of alternating sign,
  large for an unstable model) makes it coarser than QY, so the measurement keeps
  its resolution while the rows keep their range;
* the code and its increment share the code format QU, likewise from ``u_max``.

Constants: each named constant (``F``, ``H``, ``k``, ``kc``, ``c1``, ``g1``, and the
pair ``alpha, 1 - alpha``, stored so that the two add up to exactly 1) gets its own
fraction length: the largest for which its largest element fits 32 bits and its
64-bit accumulator cannot overflow over the signal ranges. A constant element whose
error exceeds ``firmware.rel_tol`` of the constant's full scale, a signal range that
does not fit, or a shift outside 0..62 raises :class:`QuantizeError` naming it.

:func:`error_bound` derives from the formats the largest difference per step between
the firmware's code and the float64 reference's, both started from the same state.

>>> from gpcemu.core.config import resolve
>>> from gpcemu.core.model import design, firmware_spec
>>> cfg = resolve(preset="proposed")
>>> qz = quantize(design(cfg), firmware_spec(cfg))
>>> qz.qy, qz.qe, qz.qu
(17, 13, 15)
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from gpcemu.core.design.gpc import GpcDesign
from gpcemu.core.design.pack import MODE_OF
from gpcemu.core.design.spec import FirmwareSpec
from gpcemu.output.errors import ConfigError
from gpcemu_firmware import layout as L

INT32_MAX = 2**31 - 1
ACC_LIMIT = 2**62  # 64-bit accumulators keep a factor 2 of headroom
SHIFT_MAX = 62


DESIGN_KEYS = "plant.*, model.*, controller.*, sim.ts_s"
"""The keys a design depends on, named when it does not quantise."""


class QuantizeError(ConfigError):
    """A design that does not quantise (one-line message naming the item)."""


@dataclass
class Constant:
    """One named constant in its Q format."""

    name: str
    value: np.ndarray  # real values (flattened)
    frac: int  # fraction length n of Qn
    stored: np.ndarray  # int64 values round(value * 2^n)

    @property
    def abs_err(self) -> np.ndarray:
        return self.stored / 2.0**self.frac - self.value

    def max_rel_err(self) -> float:
        """Largest error relative to the constant's full scale (its largest element)."""
        scale = float(np.max(np.abs(self.value))) if self.value.size else 0.0
        return float(np.max(np.abs(self.abs_err))) / scale if scale else 0.0


RATE_ENTRIES = [*range(L.ST_YH, L.ST_YH + L.NA1_MAX), L.ST_E, L.ST_ERR, L.ST_PRED, L.ST_CORR]
"""The state's entries in the rate format QY (deg/s)."""
CODE_ENTRIES = [*range(L.ST_DUH, L.ST_DUH + L.NB_MAX), L.ST_U]
"""The state's entries in the code format QU (code)."""


@dataclass
class Quantized:
    """A design in Q formats: the firmware's parameter array and what made it."""

    prm: np.ndarray  # int32[PRM_SIZE]
    qy: int  # rate format QY (deg/s)
    qe: int  # row-error format QE (deg/s)
    qu: int  # code format QU (code)
    constants: dict[str, Constant]
    signals: dict[str, float]  # bound of each signal, real units
    shifts: dict[str, int]
    accumulators: dict[str, float] = field(default_factory=dict)  # bound / 2^63

    def rate_to_q(self, x_dps) -> np.ndarray:
        """Real rates to QR integers (round half up, saturated): the gyro word."""
        v = np.floor(np.asarray(x_dps, dtype=float) * 2.0**self.qy + 0.5)
        return np.clip(v, -(2**31), INT32_MAX).astype(np.int32)

    def state_to_float(self, qst: np.ndarray) -> np.ndarray:
        """A firmware state array in the reference's units (deg/s, code)."""
        st = np.asarray(qst, dtype=float).copy()
        st[RATE_ENTRIES] /= 2.0**self.qy
        st[CODE_ENTRIES] /= 2.0**self.qu
        return st

    def state_to_q(self, st: np.ndarray) -> np.ndarray:
        """A reference state (deg/s, code) as the firmware's words: each entry rounded
        half up to its format (QY or QU), the counters zero."""
        q = np.zeros(L.ST_SIZE, dtype=np.int64)
        q[RATE_ENTRIES] = np.floor(np.asarray(st)[RATE_ENTRIES] * 2.0**self.qy + 0.5)
        q[CODE_ENTRIES] = np.floor(np.asarray(st)[CODE_ENTRIES] * 2.0**self.qu + 0.5)
        return np.clip(q, -(2**31), INT32_MAX).astype(np.int32)


def frac_for(max_abs: float) -> int:
    """The largest n with ``round(max_abs * 2^n) <= 2^31 - 1`` (62 for zero).

    >>> frac_for(0.73), frac_for(241.8), frac_for(1.0)
    (31, 23, 30)
    """
    if max_abs == 0.0:
        return SHIFT_MAX
    n = 30 - math.floor(math.log2(max_abs))
    while round(max_abs * 2.0**n) > INT32_MAX:
        n -= 1
    while round(max_abs * 2.0 ** (n + 1)) <= INT32_MAX:
        n += 1
    return n


def _constant(name: str, m, signal_q, rel_tol: float, shift_offset: int) -> Constant:
    """Matrix ``m`` (each row one accumulator: ``sum_i m[r, i] * signal_i``) in one
    format: the largest fraction length n whose largest element fits 32 bits, whose
    accumulator bound ``sum_i |stored[r, i]| * signal_q[i]`` stays below 2^62 and
    whose product shift ``n + shift_offset`` lies in 0..62."""
    rows = np.atleast_2d(np.asarray(m, dtype=float))
    v = rows.ravel()
    sig = np.broadcast_to(np.asarray(signal_q, dtype=float), rows.shape)
    n = frac_for(float(np.max(np.abs(v)))) if v.size else 0
    n = min(n, SHIFT_MAX - shift_offset)
    while v.size and float((np.abs(np.round(rows * 2.0**n)) * sig).sum(1).max()) >= ACC_LIMIT:
        n -= 1
    if n + shift_offset < 0:
        raise QuantizeError(
            f"constant {name}: its products would need a shift of "
            f"{n + shift_offset} (allowed: 0 to {SHIFT_MAX}); the design "
            f"does not quantise ({DESIGN_KEYS}, firmware.range_margin)"
        )
    c = Constant(name, v, n, np.round(v * 2.0**n).astype(np.int64))
    if c.max_rel_err() > rel_tol:
        r, col = divmod(int(np.argmax(np.abs(c.abs_err))), rows.shape[1])
        where = f"[{r},{col}]" if rows.shape[0] > 1 else f"[{col}]" if rows.shape[1] > 1 else ""
        raise QuantizeError(
            f"constant {name}{where} = {rows[r, col]:.6g} in Q{n} has an error of "
            f"{c.max_rel_err():.2g} of the constant's full scale "
            f"(allowed: firmware.rel_tol = {rel_tol:g})"
        )
    return c


def _frac_for_range(name: str, bound: float) -> int:
    n = frac_for(bound)
    if n < 0:
        raise QuantizeError(
            f"signal {name} range +-{bound:.6g} does not fit 32 bits "
            f"(firmware.rate_fullscale_dps, firmware.range_margin, controller.error_limit_dps)"
        )
    return n


RATE_SIGNALS = ("rate_meas", "rate_ref", "w", "free1", "pred", "e_raw", "e", "E_raw", "E")
"""The signals in the rate format QY; ``err`` is in QE, ``u`` and ``du`` in QU."""


def _bounds(d: GpcDesign, fw: FirmwareSpec) -> dict[str, float]:
    """Worst-case bound of every signal, real units (deg/s or code)."""
    u_max, du_max = fw.u_max_code, fw.du_max_code
    y_max, e_max = fw.rate_fullscale_dps, fw.error_limit_dps
    s_max = fw.correction_bound_dps(d.correction)
    c1 = d.c1 if fw.error_reference == "corrected" else 0.0
    free = np.abs(d.F).sum(1) * y_max + np.abs(d.H).sum(1) * du_max
    pred = free[0] + abs(d.g[0]) * du_max + abs(c1) * s_max
    return {
        "rate_meas": y_max,
        "rate_ref": y_max,
        "w": y_max,
        "free1": float(free[0]),
        "pred": float(pred),
        "e_raw": y_max + float(pred),
        "e": e_max,
        "E_raw": 2 * e_max,
        "E": e_max,
        "err": float((y_max + free).max()),
        "u": u_max,
        "du": du_max,
    }


def quantize(d: GpcDesign, fw: FirmwareSpec) -> Quantized:
    """Quantise design ``d`` for the firmware ``fw``; raise :class:`QuantizeError` if it
    does not fit."""
    u_max, du_max = fw.u_max_code, fw.du_max_code
    margin, tol = fw.range_margin, fw.rel_tol
    y_max = fw.rate_fullscale_dps
    s_max = fw.correction_bound_dps(d.correction)
    c1 = d.c1 if fw.error_reference == "corrected" else 0.0
    sig = _bounds(d, fw)
    qy = _frac_for_range("rate", margin * max(sig[k] for k in RATE_SIGNALS))
    qe = min(qy, _frac_for_range("err", margin * sig["err"]))
    qu = _frac_for_range("code", margin * (u_max + du_max))
    yq, duq, sq = y_max * 2.0**qy, du_max * 2.0**qu, s_max * 2.0**qy
    errq = np.minimum(
        (y_max + np.abs(d.F).sum(1) * y_max + np.abs(d.H).sum(1) * du_max) * 2.0**qe, 2.0**31
    )
    consts = {
        "F": _constant("F", d.F, yq, tol, 0),
        "H": _constant("H", d.H if d.nb else np.zeros((d.p, 0)), duq, tol, qu - qy),
        "alpha": _constant("alpha", [d.alpha, 1.0 - d.alpha], yq, tol, 0),
        "k": _constant("k", d.k, errq, tol, qe - qu),
        "kc": _constant("kc", [d.kc], sq, tol, qy - qu),
        "c1": _constant("c1", [c1], sq, tol, 0),
        "g1": _constant("g1", [d.g[0]], duq, tol, qu - qy),
    }
    qa = consts["alpha"].frac
    consts["alpha"].stored[1] = 2**qa - consts["alpha"].stored[0]  # alpha + (1 - alpha) = 1
    shifts = {
        "F": consts["F"].frac,
        "H": consts["H"].frac + qu - qy,
        "alpha": qa,
        "k": consts["k"].frac + qe - qu,
        "kc": consts["kc"].frac + qy - qu,
        "c1": consts["c1"].frac,
        "g1": consts["g1"].frac + qu - qy,
        "code": qu,
        "err": qy - qe,
    }
    prm = _words(d, fw, consts, shifts, qy, qu)
    fs = consts["F"].stored.reshape(d.p, d.na1)
    hs = consts["H"].stored.reshape(d.p, d.nb)
    acc = {
        "F.y": float(np.abs(fs).sum(1).max() * yq),
        "H.du": float(np.abs(hs).sum(1).max() * duq) if d.nb else 0.0,
        "alpha.w": 2.0**qa * yq,
        "k.err": float(np.sum(np.abs(consts["k"].stored) * errq)),
        "kc.s": abs(float(prm[L.PRM_KC])) * sq,
        "c1.s": abs(float(prm[L.PRM_C1])) * sq,
        "g1.du": abs(float(prm[L.PRM_G1])) * duq,
    }
    wide = np.nonzero(np.abs(prm) > INT32_MAX)[0]
    if wide.size:  # never reached by the rules above; refuse, never wrap
        raise QuantizeError(
            f"parameter word {int(wide[0])} = {int(prm[wide[0]])} does not fit "
            f"32 bits; the design does not quantise ({DESIGN_KEYS})"
        )
    return Quantized(
        prm.astype(np.int32),
        qy,
        qe,
        qu,
        consts,
        sig,
        shifts,
        {k: v / 2.0**63 for k, v in acc.items()},
    )


def _words(
    d: GpcDesign, fw: FirmwareSpec, consts: dict, shifts: dict, qy: int, qu: int
) -> np.ndarray:
    """The parameter array in int64 (its 32-bit range checked by the caller): the shape,
    the mode, the stored constants, the bounds in their formats, the shifts, the rows."""
    prm = np.zeros(L.PRM_SIZE, dtype=np.int64)
    prm[L.PRM_P], prm[L.PRM_NA1], prm[L.PRM_NB] = d.p, d.na1, d.nb
    prm[L.PRM_MODE] = MODE_OF[d.correction]
    prm[L.PRM_ALPHA], prm[L.PRM_OMA] = consts["alpha"].stored
    prm[L.PRM_KC] = consts["kc"].stored[0]
    prm[L.PRM_C1] = consts["c1"].stored[0]
    prm[L.PRM_G1] = consts["g1"].stored[0]
    prm[L.PRM_DU_MAX] = round(fw.du_max_code * 2.0**qu)
    prm[L.PRM_U_MAX] = round(fw.u_max_code * 2.0**qu)
    prm[L.PRM_E_MAX] = round(fw.error_limit_dps * 2.0**qy)
    prm[L.PRM_RATE_MAX] = round(fw.rate_fullscale_dps * 2.0**qy)
    for key, idx in (
        ("F", L.PRM_SH_F),
        ("H", L.PRM_SH_H),
        ("alpha", L.PRM_SH_ALPHA),
        ("k", L.PRM_SH_K),
        ("kc", L.PRM_SH_KC),
        ("c1", L.PRM_SH_C1),
        ("g1", L.PRM_SH_G1),
        ("code", L.PRM_SH_CODE),
        ("err", L.PRM_SH_ERR),
    ):
        prm[idx] = shifts[key]
    prm[L.PRM_K : L.PRM_K + d.p] = consts["k"].stored
    fs = consts["F"].stored.reshape(d.p, d.na1)
    hs = consts["H"].stored.reshape(d.p, d.nb)
    for j in range(d.p):
        prm[L.PRM_F + j * L.NA1_MAX : L.PRM_F + j * L.NA1_MAX + d.na1] = fs[j]
        prm[L.PRM_H + j * L.NB_MAX : L.PRM_H + j * L.NB_MAX + d.nb] = hs[j]
    return prm


def error_bound(qz: Quantized, d: GpcDesign, fw: FirmwareSpec) -> dict[str, float]:
    """Largest difference per step between the firmware and the float64 reference
    started from the same state and fed the same (quantised) inputs.

    The terms: each constant's quantisation error times the bound of the signal it
    multiplies, half an LSB per rounding shift, the softened reference's rounding
    carried down the rows by ``alpha``, and the clamp bound of ``e``/``E``.
    ``u_code`` bounds the internal code, ``code`` the integer written to the FPGA.
    """
    du_max = fw.du_max_code
    y_max, e_max = fw.rate_fullscale_dps, fw.error_limit_dps
    s_max = fw.correction_bound_dps(d.correction)
    ly, le, lu = 2.0**-qz.qy, 2.0**-qz.qe, 2.0**-qz.qu
    k = qz.constants
    dF = np.abs(k["F"].abs_err).reshape(d.p, d.na1)
    dH = np.abs(k["H"].abs_err).reshape(d.p, d.nb)
    df = dF.sum(1) * y_max + dH.sum(1) * du_max + ly  # two roundings of ly/2
    a_q = k["alpha"].stored[0] / 2.0 ** k["alpha"].frac
    da = abs(a_q - d.alpha)
    dw = np.zeros(d.p)
    prev = 0.0
    for j in range(d.p):
        prev = a_q * prev + da * 2.0 * y_max + ly / 2.0
        dw[j] = prev
    err = y_max + np.abs(d.F).sum(1) * y_max + np.abs(d.H).sum(1) * du_max
    kq = np.abs(k["k"].stored) / 2.0 ** k["k"].frac
    dacc = float(np.sum(kq * (dw + df + le / 2.0)) + np.sum(np.abs(k["k"].abs_err) * err))
    de_max = abs(round(e_max * 2.0**qz.qy) / 2.0**qz.qy - e_max)
    dkc = float(abs(k["kc"].abs_err[0])) * s_max + abs(d.kc) * de_max
    du = dacc + dkc + 2 * (lu / 2.0)
    return {"u_code": du, "code": float(math.floor(du) + 1)}


def table(qz: Quantized) -> dict:
    """The quantisation table: constants and signals, JSON-ready."""
    consts = []
    for c in qz.constants.values():
        i = int(np.argmax(np.abs(c.value))) if c.value.size else 0
        consts.append(
            {
                "name": c.name,
                "n": int(c.value.size),
                "value": float(c.value[i]) if c.value.size else 0.0,
                "q": f"Q{c.frac}",
                "stored": int(c.stored[i]) if c.value.size else 0,
                "abs_err": float(np.max(np.abs(c.abs_err))) if c.value.size else 0.0,
                "rel_err": c.max_rel_err(),
            }
        )

    def fmt(n):
        return qz.qy if n in RATE_SIGNALS else qz.qe if n == "err" else qz.qu

    sigs = [
        {
            "name": n,
            "range": float(b),
            "q": f"Q{fmt(n)}",
            "lsb": 2.0 ** -fmt(n),
            "unit": "code" if n in ("u", "du") else "deg/s",
        }
        for n, b in qz.signals.items()
    ]
    return {
        "rate_format": f"Q{qz.qy}",
        "row_error_format": f"Q{qz.qe}",
        "code_format": f"Q{qz.qu}",
        "constants": consts,
        "signals": sigs,
        "shifts": qz.shifts,
        "accumulator_use": qz.accumulators,
    }
