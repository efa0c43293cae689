"""The single-precision handoff bundle's vectors: the emulator's float32 step
(``firmware/gpc_step_f32.py``) over input segments (``gpcemu.handoff.bundle`` gives
the closed loops; inputs at the limits of single precision and tiny ones are here), with
the state digest over the floats' bit patterns.

>>> w = f32_words(np.array([1.0, -0.0, 2.0**-149], np.float32))
>>> [hex(int(x) & 0xFFFFFFFF) for x in w]
['0x3f800000', '0x0', '0x1']
"""

from __future__ import annotations

import numpy as np

from gpcemu.handoff.cbuild import state_map_f32
from gpcemu.handoff.digest import digest_words
from gpcemu.handoff.replay import states_from_reset
from gpcemu_firmware import layout as L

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
    m = state_map_f32(int(prm32[L.PRM_NA1]), int(prm32[L.PRM_NB]), qp_p)
    words = np.zeros((states.shape[0], m.size), dtype=np.int64)
    for j, idx in enumerate(m):
        if idx == L.ST_SAT:
            words[:, j] = states[:, idx].astype(np.int64)
        elif idx >= 0:
            words[:, j] = f32_words(states[:, idx])
    return digest_words(words)


def segment_vectors_f32(segs, prm32: np.ndarray, qp32: np.ndarray | None = None) -> list:
    """(meas, ref, code, digest) of each input segment (float32 rates), each from a reset
    state: the float32 step (the constrained step's with ``qp32``)."""
    out = []
    qp_p = int(prm32[L.PRM_P]) if qp32 is not None and qp32.size else 0
    for meas, ref in segs:
        code, states = states_from_reset(prm32, qp32, meas, ref)
        out.append((meas, ref, code, state_digests_f32(states, prm32, qp_p)))
    return out


def vector_text_f32(segs) -> str:
    lines = [
        "# gpcemu test vectors (single precision): R = reset; V rate_meas rate_ref "
        "expected_code state_digest; rates as the hex bit patterns of their floats"
    ]
    for meas, ref, code, dig in segs:
        lines.append("R")
        mw = np.ascontiguousarray(meas, np.float32).view(np.uint32).tolist()
        rw = np.ascontiguousarray(ref, np.float32).view(np.uint32).tolist()
        lines += [
            f"V 0x{a:08x} 0x{b:08x} {c} {d}"
            for a, b, c, d in zip(mw, rw, code.tolist(), dig.tolist())
        ]
    return "\n".join(lines) + "\n"
