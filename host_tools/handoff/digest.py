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

from gpcemu.handoff.cbuild import state_map
from gpcemu_firmware import layout as L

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


VECTOR_RESET_WORD = 0x52
"""The word an ``R`` line (a reset) adds to the vectors' evidence digest (ASCII R)."""


def vector_evidence(text: str) -> tuple[int, int]:
    """How much evidence a ``vectors.txt`` holds, as the bundle's driver reads it: the
    number of ``V`` lines and the FNV-1a digest of every word of the file in order (an
    ``R`` line the word :data:`VECTOR_RESET_WORD`, a ``V`` line its four numbers mod 2^32,
    decimal or ``0x`` hex). The driver fails unless it saw exactly these.

    >>> vector_evidence("# c\\nR\\nV 1 -2 3 4\\n")[0]
    1
    """
    words: list[int] = []
    count = 0
    for line in text.splitlines():
        f = line.split()
        if not f or f[0].startswith("#"):
            continue
        if f[0] == "R":
            words.append(VECTOR_RESET_WORD)
        elif f[0] == "V":
            words += [int(x, 0) & 0xFFFFFFFF for x in f[1:5]]
            count += 1
    h = FNV_BASIS
    for w in words:
        for b in range(4):
            h = ((h ^ ((w >> (8 * b)) & 0xFF)) * FNV_PRIME) & 0xFFFFFFFF
    return count, h


def vectors_header(text: str) -> str:
    """``gpc_vectors.h``: the evidence the driver must see in ``vectors.txt``."""
    count, h = vector_evidence(text)
    return (
        "/* gpc_vectors.h: part of the gpcemu handoff, written with vectors.txt. How much\n"
        " * evidence the driver must see there: exactly GPC_VECTOR_COUNT vectors, and the\n"
        " * FNV-1a digest of every word of the file in order (an R line the word 0x52, a V\n"
        " * line its four numbers) equal to GPC_VECTOR_DIGEST. Fewer vectors, a truncated or\n"
        " * edited line, an empty or unreadable file: the test fails. */\n"
        "#ifndef GPC_VECTORS_H\n#define GPC_VECTORS_H\n\n#include <stdint.h>\n\n"
        f"#define GPC_VECTOR_COUNT UINT32_C({count})\n"
        f"#define GPC_VECTOR_DIGEST UINT32_C({h})\n"
        f"#define GPC_VECTOR_RESET_WORD UINT32_C({VECTOR_RESET_WORD})\n\n#endif\n"
    )
