"""The 32-bit digest of the controller state that each test vector carries.

FNV-1a (offset basis 2166136261, prime 16777619, arithmetic mod 2^32) over the state's
words in the order of ``gpc_state_t``'s fields (``yh[]``, ``duh[]``, ``u``, ``e_int``,
``err``, ``pred``, ``corr``, ``sat_count``, ``ovf_count``; with the constrained step then
``qp_sp``, ``qp_step``, ``qp_y[]``), each word as four bytes, least
significant first. It is defined on the values, not the memory, so it is the same on a
16-bit-int AVR, a Cortex-M4 and the host. ``templates/gpc_digest.h`` is the C of it.

>>> hex(digest_words(np.zeros((1, 3), np.int64))[0])
'0xe23c62b5'
"""

from __future__ import annotations

import numpy as np

from firmware import layout as L
from host_tools.handoff.cbuild import state_map

FNV_BASIS = 2166136261
FNV_PRIME = 16777619


def digest_words(words: np.ndarray) -> np.ndarray:
    """The digest of each row of ``words`` (int, any sign: taken mod 2^32)."""
    w = np.asarray(words, dtype=np.int64) & 0xFFFFFFFF
    h = np.full(w.shape[0], FNV_BASIS, dtype=np.uint64)
    for j in range(w.shape[1]):
        for b in range(4):
            h ^= ((w[:, j] >> (8 * b)) & 0xFF).astype(np.uint64)
            h = (h * np.uint64(FNV_PRIME)) & np.uint64(0xFFFFFFFF)
    return h.astype(np.int64)


def state_words(states: np.ndarray, na1: int, nb: int, qp_p: int = 0) -> np.ndarray:
    """Firmware-layout states (rows of ``ST_SIZE``, then ``QS_SIZE`` with the constrained
    step) as ``gpc_state_t``'s words (the unused increment word when ``nb = 0`` is 0, as
    ``gpc_init`` leaves it)."""
    m = state_map(na1, nb, qp_p)
    out = np.zeros((states.shape[0], m.size), dtype=np.int64)
    for word, idx in enumerate(m):
        if idx >= 0:
            out[:, word] = states[:, idx]
    return out


def state_digests(states: np.ndarray, prm: np.ndarray, qp_p: int = 0) -> np.ndarray:
    """The digest of each firmware state row for the design ``prm``."""
    return digest_words(state_words(states, int(prm[L.PRM_NA1]), int(prm[L.PRM_NB]), qp_p))
