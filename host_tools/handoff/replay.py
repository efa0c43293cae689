"""The firmware step replayed over arrays of input words: one kernel for every arithmetic
and law, the reference side of every comparison with the C (the bundle's vectors, SIL's
open loop, the bench's generic step).

:func:`replay` is compiled once per arithmetic (the state's type: int32 words of the
Q-format firmware, float32 of the FPU firmware) and law (``qp`` None: the clamp step);
the step is the one the emulated loop runs (:func:`gpcemu_emulator.controller.firmware_step`).

>>> import numpy as np
>>> from gpcemu_firmware import layout as L
>>> prm = np.zeros(L.PRM_SIZE, np.float32)
>>> prm[[L.PRM_P, L.PRM_NA1]] = 1
>>> code, states = states_from_reset(prm, None, np.ones(3, np.float32), np.ones(3, np.float32))
>>> code.tolist(), states.shape, states.dtype.name
([0, 0, 0], (3, 14), 'float32')
"""

from __future__ import annotations

import numpy as np

from gpcemu_emulator.controller import firmware_step
from gpcemu_firmware import layout as L
from gpcemu_firmware import qp_layout as Q
from gpcemu_firmware.jit import kernel


@kernel()
def replay(st, prm, qs, qp, meas, ref, code, pred, states):
    """The step of ``st``'s arithmetic (constrained when ``qp`` is an array) over the rate
    words ``meas``, ``ref`` from the state ``st`` (and ``qs``), advanced in place: each
    call's code into ``code``, its one-step prediction word into ``pred`` (None: not
    kept), the state after it into the rows of ``states`` (None: not kept; with ``qs``,
    the problem state beside it, ``ST_SIZE`` words then ``QS_SIZE``)."""
    for i in range(meas.size):
        code[i] = np.int32(firmware_step(st, prm, qs, qp, meas[i], ref[i]))
        if pred is not None:
            pred[i] = st[L.ST_PRED]
        if states is not None:
            states[i, : L.ST_SIZE] = st
            if qs is not None:
                states[i, L.ST_SIZE :] = qs


def states_from_reset(
    prm: np.ndarray, qp: np.ndarray | None, meas: np.ndarray, ref: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """``(codes, the state after every call)`` of the step whose parameters are ``prm``
    (its type the arithmetic: int32 or float32; constrained with the problem's ``qp``)
    from reset over the input words ``meas``, ``ref`` (of the same type); with ``qp`` the
    problem state beside each state row."""
    word = prm.dtype
    meas, ref = np.ascontiguousarray(meas, word), np.ascontiguousarray(ref, word)
    code = np.zeros(meas.size, np.int32)
    st = np.zeros(L.ST_SIZE, word)
    if qp is None:
        states = np.zeros((meas.size, L.ST_SIZE), word)
        replay(st, prm, None, None, meas, ref, code, None, states)
    else:
        states = np.zeros((meas.size, L.ST_SIZE + Q.QS_SIZE), word)
        replay(st, prm, np.zeros(Q.QS_SIZE, word), qp, meas, ref, code, None, states)
    return code, states
