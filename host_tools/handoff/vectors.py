"""The bundle's test vectors, in either arithmetic: segments of calls from reset, each
call's rate words, the emulator's expected code and the digest of the state after it.

The segments are the emulated closed loop of every scenario under the bundle's own
firmware (:data:`VECTOR_SCENARIOS`), then inputs at the limits of the arithmetic's words
(:func:`limit_inputs`: int32 extremes and the full scale; :func:`limit_inputs_f32`: the
largest finite singles, subnormals, any finite bit pattern), and for single precision
short runs on tiny inputs whose results are subnormal (:func:`tiny_segments`). The
expected codes and states are the firmware's replayed over the same words
(:func:`gpcemu.handoff.replay.states_from_reset`); the digest is ``gpc_digest.h``'s
(:mod:`gpcemu.handoff.digest`: Q-format words as they are, floats by their bit
patterns, -0 as +0).

>>> w = f32_words(np.array([1.0, -0.0, 2.0**-149], np.float32))
>>> [hex(int(x) & 0xFFFFFFFF) for x in w]
['0x3f800000', '0x0', '0x1']
"""

from __future__ import annotations

import numpy as np

from gpcemu.core.config import Config, resolve
from gpcemu.core.design.quantize import Quantized
from gpcemu.core.simulate import simulate
from gpcemu.handoff.arithmetic import CDesign
from gpcemu.handoff.cbuild import state_map
from gpcemu.handoff.digest import digest_words, state_digests
from gpcemu.handoff.replay import states_from_reset
from gpcemu_firmware import layout as L

VECTOR_SCENARIOS = {"step": 0.3, "square": 4.0, "rocking": 2.0}
LIMIT_VECTORS = 3000


def vectors(cfg: Config, d: CDesign) -> list[tuple[np.ndarray, ...]]:
    """Segments of (rate words meas, ref, expected code, digest of the state after the
    call), each from a reset state, of the design ``d`` of ``cfg``."""
    runs = scenario_runs(cfg, d.arithmetic.name)
    if d.arithmetic.single:
        segs = [
            (r.rate_meas_dps.astype(np.float32), r.rate_ref_dps.astype(np.float32)) for r in runs
        ]
        segs.append(limit_words(d, LIMIT_VECTORS, seed=7))
        segs += tiny_segments(TINY_SEGMENTS, TINY_CALLS, seed=8)
    else:
        assert d.qz is not None
        segs = [(d.qz.rate_to_q(r.rate_meas_dps), d.qz.rate_to_q(r.rate_ref_dps)) for r in runs]
        segs.append(limit_words(d, LIMIT_VECTORS, seed=7))
    return [(m, r, *segment(d, m, r)) for m, r in segs]


def limit_words(d: CDesign, n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """``n`` calls' rate words at and around the limits of the design's arithmetic
    (:func:`limit_inputs` or :func:`limit_inputs_f32`)."""
    if d.arithmetic.single:
        return limit_inputs_f32(n, float(d.prm[L.PRM_RATE_MAX]), seed)
    assert d.qz is not None
    return limit_inputs(n, d.qz, seed)


def segment(d: CDesign, meas: np.ndarray, ref: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(codes, state digests)`` of one segment of input words from reset."""
    code, states = states_from_reset(d.prm, d.qp, meas, ref)
    if d.arithmetic.single:
        return code, state_digests_f32(states, d.prm, d.qp_p)
    return code, state_digests(states, d.prm, d.qp_p)


VECTOR_HEADERS = {
    "fixed": "# gpcemu test vectors: R = reset; V rate_meas rate_ref expected_code "
    "state_digest (gpc_digest.h)",
    "float32": "# gpcemu test vectors (single precision): R = reset; V rate_meas rate_ref "
    "expected_code state_digest; rates as the hex bit patterns of their floats",
}
"""The first line of each arithmetic's ``vectors.txt``."""


def _rate_text(words: np.ndarray, single: bool) -> list[str]:
    """Rate words as the driver reads them: decimal int32, or a float's bit pattern in
    hexadecimal."""
    if single:
        return [f"0x{w:08x}" for w in np.ascontiguousarray(words, np.float32).view(np.uint32)]
    return [str(w) for w in words.tolist()]


def vector_text(segs, d: CDesign) -> str:
    """``vectors.txt`` of the segments, as the design's driver reads them."""
    single = d.arithmetic.single
    lines = [VECTOR_HEADERS[d.arithmetic.name]]
    for meas, ref, code, dig in segs:
        lines.append("R")
        lines += [
            f"V {a} {b} {c} {e}"
            for a, b, c, e in zip(
                _rate_text(meas, single), _rate_text(ref, single), code.tolist(), dig.tolist()
            )
        ]
    return "\n".join(lines) + "\n"


def scenario_runs(cfg: Config, controller: str) -> list:
    """The emulated closed loop of each of :data:`VECTOR_SCENARIOS` under ``controller``,
    the rest of ``cfg`` as it is."""
    flat = {f"{sec}.{k}": v for sec, vals in cfg.to_dict().items() for k, v in vals.items()}
    return [
        simulate(
            resolve(
                flags={
                    **flat,
                    "scenario.name": name,
                    "scenario.duration_s": dur,
                    "sim.controller": controller,
                }
            )
        )
        for name, dur in VECTOR_SCENARIOS.items()
    ]


def limit_inputs(n: int, qz: Quantized, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Inputs at and around the range limits: int32 extremes, the full scale, zero,
    and servo-sized values, in random order."""
    rng = np.random.default_rng(seed)
    ymax = int(qz.prm[L.PRM_RATE_MAX])
    pool = np.array(
        [-(2**31), 2**31 - 1, ymax, -ymax, ymax + 1, -ymax - 1, 0, 1, -1], dtype=np.int64
    )
    pick = rng.integers(0, 3, size=(2, n))
    out = []
    for row in pick:
        v = np.where(
            row == 0,
            rng.choice(pool, n),
            np.where(
                row == 1, rng.integers(-(2**31), 2**31, n), rng.normal(0, 5 * 2.0**qz.qy, n).round()
            ),
        )
        out.append(np.clip(v, -(2**31), 2**31 - 1).astype(np.int32))
    return out[0], out[1]


F32_MAX = float(np.finfo(np.float32).max)
TINY = 2.0**-126  # the smallest normal single


def f32_words(x: np.ndarray) -> np.ndarray:
    """Singles as their bit patterns (int64, 0 .. 2^32 - 1), -0 read as +0 (the digest's
    rule: the sign of a zero is not state)."""
    w = np.ascontiguousarray(x, dtype=np.float32).view(np.uint32).astype(np.int64)
    return np.where(w == 0x80000000, 0, w)


def limit_inputs_f32(n: int, rate_max_dps: float, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Finite single-precision inputs at and around the limits, in random order: the
    largest finite singles, the full scale and just beyond it, zeros of both signs,
    subnormals (flushed on input), tiny normals (whose products with the design's
    constants are subnormal: flushed results), any finite bit pattern, servo-sized
    rates."""
    rng = np.random.default_rng(seed)
    fs = np.float32(rate_max_dps)
    pool = np.array(
        [
            F32_MAX,
            -F32_MAX,
            fs,
            -fs,
            np.nextafter(fs, np.float32(np.inf)),
            0.0,
            -0.0,
            2.0**-149,
            -(2.0**-149),
            TINY,
            -TINY,
            1.0,
            -1.0,
        ],
        dtype=np.float32,
    )
    out = []
    for _ in range(2):
        kind = rng.integers(0, 5, size=n)
        bits = rng.integers(0, 2**32, size=n, dtype=np.uint64).astype(np.uint32).view(np.float32)
        finite = np.where(np.isfinite(bits), bits, np.float32(0.0))
        tiny = (rng.uniform(0.5, 64.0, n) * TINY * rng.choice([-1.0, 1.0], n)).astype(np.float32)
        servo = rng.normal(0.0, 5.0, n).astype(np.float32)
        v = np.select(
            [kind == 0, kind == 1, kind == 2, kind == 3],
            [rng.choice(pool, n), finite, tiny, servo],
            rng.uniform(-2.0, 2.0, n).astype(np.float32) * fs,
        )
        out.append(v.astype(np.float32))
    return out[0], out[1]


TINY_SEGMENTS, TINY_CALLS = 60, 6


def tiny_segments(n_seg: int, calls: int, seed: int) -> list[tuple[np.ndarray, np.ndarray]]:
    """Short runs from reset on inputs within 2^-126 .. 2^-120 of zero (either sign,
    subnormal ones among them): from a zero state the step's products and differences of
    such values are subnormal, so each flush of a result decides bits of the state."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n_seg):
        mag = rng.uniform(0.25, 64.0, (2, calls)) * TINY * rng.choice([-1.0, 1.0], (2, calls))
        v = mag.astype(np.float32)
        out.append((v[0], v[1]))
    return out


def state_digests_f32(states: np.ndarray, prm32: np.ndarray, qp_p: int = 0) -> np.ndarray:
    """The digest (``templates/gpc_digest.h``) of each float32 state row (with the
    constrained step's problem state beside it when ``qp_p``)."""
    m = state_map(int(prm32[L.PRM_NA1]), int(prm32[L.PRM_NB]), qp_p, ovf=False)
    words = np.zeros((states.shape[0], m.size), dtype=np.int64)
    for j, idx in enumerate(m):
        if idx == L.ST_SAT:
            words[:, j] = states[:, idx].astype(np.int64)
        elif idx >= 0:
            words[:, j] = f32_words(states[:, idx])
    return digest_words(words)
