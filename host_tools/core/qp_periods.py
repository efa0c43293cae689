"""The constrained step's a posteriori certificate in every period of a run.

The run's controller is replayed on the inputs it saw (its measured rates and set-points,
as the loop handed them to the step: the Q-format firmware's rate words, the float32
firmware's singles, the float64 reference's doubles), from a fresh state, and after each
call its multipliers give a duality gap (:func:`gpcemu.core.design.qp.posterior`): a
bound, for that period, on how far its plan is from the optimal one. The replay's codes
must be the run's, code for code, or the certificate would be of another run
(:class:`gpcemu.output.errors.InvariantError`).

``qp_uncertified_periods`` counts the periods whose bound on the predicted rates exceeds
``controller.qp_rate_tol_dps`` (the tolerance the iteration count was chosen for on the
design run); ``qp_worst_rate_bound_dps`` and ``qp_worst_first_move_bound_code`` are the
worst period's bounds. A run with faults is not replayed (a missed period is not a call
of the step): its figures are None.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

import numpy as np

from gpcemu.core import build
from gpcemu.core.design.qp import QpDesign, posterior_many
from gpcemu.core.plan import Plan
from gpcemu.output.errors import InvariantError
from gpcemu_emulator.controller import arithmetic, firmware_steps, to_rate_word
from gpcemu_firmware import layout as L
from gpcemu_firmware import qp_layout as Q

KEYS = ("qp_uncertified_periods", "qp_worst_rate_bound_dps", "qp_worst_first_move_bound_code")
"""The metrics this module gives a constrained run."""


def _words(qs: np.ndarray, p: int) -> dict[str, np.ndarray]:
    """A floating-point solver's words as :func:`posterior` takes them (the layout's
    blocks as they are: the float solvers hold them in real units), copied: the solver
    writes its state in place, and a view of a float64 state would be the last period's
    by the time a feed's periods are certified together."""
    rows = lambda at: np.array(qs[at : at + Q.ROWS_MAX], float).reshape(Q.GROUPS, -1)[:, :p]
    return {
        "zu": np.array(qs[Q.QS_ZU : Q.QS_ZU + p], float),
        "y": rows(Q.QS_Y),
        "ubh": rows(Q.QS_UBH),
        "ubl": rows(Q.QS_UBL),
        "th": rows(Q.QS_TH),
        "tl": rows(Q.QS_TL),
    }


class _Replay(NamedTuple):
    """A fresh controller's step on a run's inputs, and what its certificate needs."""

    call: Callable[[float, float], int]  # one period: (rate, set-point) deg/s -> code
    words: Callable[[], dict]  # the solver's words after the call, as posterior takes them
    u_prev: Callable[[], float]  # the code before the call, code units
    design: QpDesign
    du_max: float
    u_max: float
    step: float


def _replay(plan: Plan) -> _Replay:
    c = plan.controller()
    st, prm, qs, qp = c.st, c.prm, c.qs, c.qp
    step = firmware_steps(str(st.dtype))[1]
    qz, qq = plan.quantized, plan.quantized_qp
    if qz is not None and qq is not None:
        lu, scale = 2.0**-qz.qu, float(1 << qz.qy)
        prev = [0.0]

        def call(y: float, s: float) -> int:
            prev[0] = st[L.ST_U] * lu
            return int(step(st, prm, qs, qp, to_rate_word(y, scale), to_rate_word(s, scale)))

        du_max, u_max = prm[L.PRM_DU_MAX] * lu, prm[L.PRM_U_MAX] * lu
        return _Replay(
            call, lambda: qq.to_float(qs), lambda: prev[0], qq.design, du_max, u_max, qq.step
        )
    design = plan.qp_design
    if design is None:
        raise InvariantError("a constrained plan in floating point without its problem")
    cast = np.float32 if arithmetic(c) == "float32" else float
    prev_f = [0.0]

    def call_f(y: float, s: float) -> int:
        prev_f[0] = float(st[L.ST_U])
        return int(step(st, prm, qs, qp, cast(y), cast(s)))

    return _Replay(
        call_f,
        lambda: _words(qs, design.p),
        lambda: prev_f[0],
        design,
        float(prm[L.PRM_DU_MAX]),
        float(prm[L.PRM_U_MAX]),
        float(qp[Q.QP_STEP]),
    )


class Certifier:
    """The :data:`KEYS` of a constrained run, fed its periods in order (a whole run, or
    chunk after chunk: the replay's state carries over). The controller steps period by
    period; the certificates of a feed's periods are computed together
    (:func:`gpcemu.core.design.qp.posterior_many`)."""

    def __init__(self, plan: Plan):
        self.skip = build.fault_window(plan.cfg) is not None
        self.tol = plan.cfg.controller.qp_rate_tol_dps
        self.replay = None if self.skip else _replay(plan)
        self.n = 0
        self.out: dict = {"qp_uncertified_periods": 0} | dict.fromkeys(KEYS[1:], 0.0)

    def feed(self, rate_meas_dps: np.ndarray, rate_ref_dps: np.ndarray, code) -> None:
        """The next periods: the inputs the step saw and the codes it gave."""
        r = self.replay
        if r is None:
            return
        codes = np.asarray(code)
        ys, ss = np.asarray(rate_meas_dps).tolist(), np.asarray(rate_ref_dps).tolist()
        words: list[dict] = []
        u_prev = np.empty(len(ys))
        for k, (y, s) in enumerate(zip(ys, ss, strict=True)):
            got = r.call(y, s)
            if got != codes[k]:
                raise InvariantError(
                    f"the certificate's replay gave code {got} in period {self.n + k}, "
                    f"the run {codes[k]}"
                )
            words.append(r.words())
            u_prev[k] = r.u_prev()
        self.n += len(ys)
        if not words:
            return
        stacked = {key: np.stack([w[key] for w in words]) for key in words[0]}
        post = posterior_many(r.design, stacked, u_prev, r.du_max, r.u_max, r.step)
        out = self.out
        out["qp_uncertified_periods"] += int((post["rate_dps"] > self.tol).sum())
        out["qp_worst_rate_bound_dps"] = max(
            out["qp_worst_rate_bound_dps"], float(post["rate_dps"].max())
        )
        out["qp_worst_first_move_bound_code"] = max(
            out["qp_worst_first_move_bound_code"], float(post["first_move_code"].max())
        )

    def result(self) -> dict:
        """The figures (None for a run with faults, which is not replayed)."""
        return dict.fromkeys(KEYS) if self.skip else dict(self.out)
