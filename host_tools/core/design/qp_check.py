"""The constrained step's a posteriori certificate over a run: the fixed-point firmware
replayed period by period, each period's multipliers turned into a duality gap
(``gpcemu.core.design.qp.posterior``): a bound, for that period, on how far the plan it
found is from the optimal one. :func:`observed` replays a run's quantised inputs;
:func:`replay_ideal` closes the loop itself, on the ideal plant."""

from __future__ import annotations

from typing import NamedTuple, Protocol

import numpy as np

from gpcemu.core.design.qp import QpDesign, posterior
from gpcemu.core.design.quantize import Quantized
from gpcemu_emulator.controller import to_rate_word
from gpcemu_firmware import layout as L
from gpcemu_firmware import qp_layout as Q
from gpcemu_firmware.gpc_step import gpc_qp_step


class IdealRun(NamedTuple):
    """A closed loop on the ideal plant: its zero-order-hold matrices per control period
    and its set-points and base rate, deg/s."""

    ad: np.ndarray
    bd: np.ndarray
    sp_dps: np.ndarray
    base_dps: np.ndarray


class QuantizedQp(Protocol):
    """What the replay needs of a constrained step's quantisation
    (``gpcemu.core.design.quantize_qp.QuantizedQp``)."""

    prm: np.ndarray
    design: QpDesign

    @property
    def step(self) -> float: ...

    def to_float(self, qs: np.ndarray) -> dict[str, np.ndarray]: ...


class _Worst:
    """The firmware's state and the worst period's certificate so far."""

    def __init__(self, qz: Quantized, qq: QuantizedQp):
        self.qz, self.qq = qz, qq
        self.st = np.zeros(L.ST_SIZE, dtype=np.int32)
        self.qs = np.zeros(Q.QS_SIZE, dtype=np.int32)
        self.lu = 2.0**-qz.qu
        self.du_max = qz.prm[L.PRM_DU_MAX] * self.lu
        self.u_max = qz.prm[L.PRM_U_MAX] * self.lu
        self.worst = {"gap": 0.0, "first_move_code": 0.0, "rate_dps": 0.0}
        self.steps = 0

    def step(self, rate_q: int, ref_q: int) -> int:
        """One call of the firmware and its certificate; the code."""
        u_prev = self.st[L.ST_U] * self.lu
        code = int(gpc_qp_step(self.st, self.qz.prm, self.qs, self.qq.prm, rate_q, ref_q))
        qq = self.qq
        post = posterior(qq.design, qq.to_float(self.qs), u_prev, self.du_max, self.u_max, qq.step)
        for k in self.worst:
            self.worst[k] = max(self.worst[k], post[k])
        self.steps += 1
        return code

    def result(self) -> dict[str, float]:
        return {"steps": self.steps, **self.worst, "overflows": int(self.st[L.ST_OVF])}


def observed(qz: Quantized, qq: QuantizedQp, rate_q, ref_q) -> dict[str, float]:
    """The worst period's gap and bounds over the inputs ``rate_q``, ``ref_q`` (QY
    words), with the firmware's overflow count."""
    w = _Worst(qz, qq)
    for a, b in zip(np.asarray(rate_q).tolist(), np.asarray(ref_q).tolist()):
        w.step(a, b)
    return w.result()


def replay_ideal(
    run: IdealRun, qz: Quantized, qq: QuantizedQp, stop_above_dps: float | None = None
) -> dict[str, float]:
    """:func:`observed` over the set-points of ``run``, the fixed-point step in the loop
    with its ideal plant (what ``gpcemu_emulator.ideal_loop.run_ideal`` runs: the rate
    words rounded as there). ``stop_above_dps``: the replay ends at the first period whose
    rate bound exceeds it (``stopped`` then True, the figures those of the periods run:
    the worst so far, a lower bound of the whole run's), as a search that only asks
    whether the whole run is within a tolerance needs."""
    ad, bd, sp, base = run
    scale = float(1 << qz.qy)
    w = _Worst(qz, qq)
    x0 = x1 = 0.0
    for n in range(sp.size):
        y = x0 + base[n]
        c = w.step(int(to_rate_word(y, scale)), int(to_rate_word(sp[n], scale)))
        if stop_above_dps is not None and w.worst["rate_dps"] > stop_above_dps:
            return {**w.result(), "stopped": True}
        x0, x1 = (
            ad[0, 0] * x0 + ad[0, 1] * x1 + bd[0] * c,
            ad[1, 0] * x0 + ad[1, 1] * x1 + bd[1] * c,
        )
    return {**w.result(), "stopped": False}
