"""The constrained step's a posteriori certificate over a run: the fixed-point firmware
replayed period by period on a run's quantised inputs, each period's multipliers turned
into a duality gap (``host_tools.design.qp.posterior``): a bound, for that period, on
how far the plan it found is from the optimal one."""

from __future__ import annotations

import numpy as np

from firmware import layout as L
from firmware import qp_layout as Q
from firmware.gpc_step import gpc_qp_step
from host_tools.design.qp import posterior
from host_tools.design.quantize import Quantized
from host_tools.design.quantize_qp import QuantizedQp


def observed(qz: Quantized, qq: QuantizedQp, rate_q, ref_q) -> dict[str, float]:
    """The worst period's gap and bounds over the inputs ``rate_q``, ``ref_q`` (QY
    words), with the firmware's overflow count."""
    st = np.zeros(L.ST_SIZE, dtype=np.int32)
    qs = np.zeros(Q.QS_SIZE, dtype=np.int32)
    lu = 2.0**-qz.qu
    du_max, u_max = qz.prm[L.PRM_DU_MAX] * lu, qz.prm[L.PRM_U_MAX] * lu
    worst = {"gap": 0.0, "first_move_code": 0.0, "rate_dps": 0.0}
    for a, b in zip(np.asarray(rate_q).tolist(), np.asarray(ref_q).tolist()):
        u_prev = st[L.ST_U] * lu
        gpc_qp_step(st, qz.prm, qs, qq.prm, a, b)
        post = posterior(qq.design, qq.to_float(qs), u_prev, du_max, u_max, qq.step)
        for k in worst:
            worst[k] = max(worst[k], post[k])
    return {"steps": int(np.size(rate_q)), **worst, "overflows": int(st[L.ST_OVF])}
