"""The constrained step's solver against the plain numpy one (tests/slow_qp.py) and the
exact solution (DAQP): the formulation, the KKT conditions, the Numba twins, the a priori
certificate (a planted wrong step size fails it) and the a posteriori one."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gpcemu.core import model
from gpcemu.core.config import resolve
from gpcemu.core.design.qp import certificate, feasible_plan, pack_qp, posterior
from gpcemu_firmware import qp_layout as Q
from gpcemu_firmware.layout import P_MAX
from gpcemu_firmware.qp_solve import qp_first_move
from gpcemu_firmware.qp_solve_float import qp_first_move_float
from gpcemu_testing.designs import qp_problem, qp_words
from gpcemu_testing.slow_qp import Problem, exact, fista, rhs


def cfg_for(p: int, envelope: str = "step", **flags):
    """A constrained design with N = 12 set (p = 16 has no certified count of its own:
    tests/host_tools/core/design/test_qp_iterations.py)."""
    return resolve(
        "proposed",
        flags={
            "controller.p": p,
            "controller.constraints": "qp",
            "controller.envelope": envelope,
            "controller.qp_iterations": 12,
            **flags,
        },
    )


def problems(cfg, n: int, seed: int):
    """Random periods over the operating range: row errors of every magnitude from
    0.01 deg/s to the range, any previous code."""
    rng = np.random.default_rng(seed)
    p, R = cfg.controller.p, cfg.controller.qp_range_dps
    u_max, du_max = model.limits(cfg)
    out = []
    for _ in range(n):
        r = R * 10 ** rng.uniform(-4, 0)
        out.append(
            Problem(
                rc=rng.uniform(-r, r, p),
                fc=rng.uniform(-r, r, p),
                sp=rng.uniform(-r, r) / 2,
                step=rng.uniform(-r, r),
                u_prev=float(rng.uniform(-u_max, u_max)),
                du_max=du_max,
                u_max=u_max,
            )
        )
    return out


@pytest.mark.parametrize("p", [1, 6])
def test_the_dual_iteration_converges_to_the_exact_optimum(p):
    """FISTA on this dual, run long, reaches DAQP's optimum: rows, right-hand sides,
    bounds and the penalty are the problem DAQP solves."""
    cfg = cfg_for(p)
    q = qp_problem(cfg, cfg.controller.qp_iterations)
    for pb in problems(cfg, 12, seed=p):
        z, value, _ = exact(q, pb)
        z0, _, dual = fista(q, pb, np.zeros(Q.GROUPS * p), 3000)
        assert dual <= value + 1e-7 * (1 + abs(value))  # weak duality
        assert value - dual <= 1e-6 * (1 + abs(value))
        assert abs(z0 - z[0]) <= 0.5


@pytest.mark.parametrize("p", [1, 6, 16])
def test_the_exact_solution_meets_the_kkt_conditions(p):
    cfg = cfg_for(p)
    q = qp_problem(cfg, cfg.controller.qp_iterations)
    for pb in problems(cfg, 8, seed=10 + p):
        z, _, y = exact(q, pb)  # y: signed multipliers of the scaled rows
        up, dn, ubh, ubl, _, _ = rhs(q, pb)
        zu = q.Kf @ pb.rc
        az = q.A @ z
        hard = slice(0, 2 * p)
        scale = float(np.abs(q.H @ zu).max()) + 1e-12
        tol = 1e-6 * (1 + np.abs(up[hard]) + np.abs(dn[hard]))
        assert np.all(az[hard] <= up[hard] + tol) and np.all(az[hard] >= dn[hard] - tol)
        assert np.all(y <= ubh * (1 + 1e-5) + 1e-9) and np.all(y >= -ubl * (1 + 1e-5) - 1e-9)
        station = q.H @ z - q.H @ zu + (q.A * q.scale[:, None]).T @ y
        assert np.abs(station).max() <= 1e-6 * scale
        # complementarity: a multiplier acts only where its bound is reached
        gap_up = np.abs(np.maximum(y[hard], 0) * (up[hard] - az[hard]) * q.scale[hard])
        gap_dn = np.abs(np.minimum(y[hard], 0) * (az[hard] - dn[hard]) * q.scale[hard])
        assert max(gap_up.max(), gap_dn.max()) <= 1e-6 * (1 + scale * float(np.abs(z).max()))


def _qs_float(q, pb: Problem, y_last):
    """The solver's state for ``pb`` with ``y_last`` the last period's multipliers."""
    qs = np.zeros(Q.QS_SIZE)
    qs[Q.QS_RC : Q.QS_RC + q.p] = pb.rc
    qs[Q.QS_FC : Q.QS_FC + q.p] = pb.fc
    qs[Q.QS_STEP] = pb.step
    rows = np.zeros((Q.GROUPS, P_MAX))
    rows[:, : q.p] = y_last.reshape(Q.GROUPS, q.p)
    qs[Q.QS_Y : Q.QS_Y + Q.ROWS_MAX] = rows.ravel()
    return qs


def shifted(y_last, p):
    """The warm start: each group's multipliers one move on, the last one 0."""
    rows = y_last.reshape(Q.GROUPS, p)
    return np.c_[rows[:, 1:], np.zeros(Q.GROUPS)].ravel()


def _solve_float(q, pb, y_last):
    qs = _qs_float(q, pb, y_last)
    z0 = qp_first_move_float(qs, pack_qp(q), q.p, q.n_iter, pb.u_prev, pb.du_max, pb.u_max, pb.sp)
    y = qs[Q.QS_Y : Q.QS_Y + Q.ROWS_MAX].reshape(Q.GROUPS, P_MAX)[:, : q.p]
    return z0, y, qs


@pytest.mark.parametrize("p", [1, 6, 16])
def test_the_numba_float64_solver_is_the_plain_one(p):
    cfg = cfg_for(p)
    q = qp_problem(cfg, cfg.controller.qp_iterations)
    rng = np.random.default_rng(p)
    for pb in problems(cfg, 10, seed=20 + p):
        y_last = rng.uniform(0, 1, Q.GROUPS * p) * (rng.uniform() < 0.5)
        z0, y, _ = _solve_float(q, pb, y_last)
        ref, y_ref, _ = fista(q, pb, shifted(y_last, p), q.n_iter)
        assert z0 == pytest.approx(ref, rel=1e-9, abs=1e-6)
        assert np.allclose(y.ravel(), y_ref, rtol=1e-9, atol=1e-9)


def _solve_fixed(qq, pb: Problem):
    """The fixed-point solver on ``pb`` quantised to its formats, cold start."""
    f = qq.formats
    p = qq.design.p
    qs = np.zeros(Q.QS_SIZE, dtype=np.int32)
    word = lambda x, n: np.clip(np.floor(np.asarray(x) * 2.0**n + 0.5), -(2**31), 2**31 - 1)
    qs[Q.QS_RC : Q.QS_RC + p] = word(pb.rc, f["QE"])
    qs[Q.QS_FC : Q.QS_FC + p] = word(pb.fc, f["QE"])
    qs[Q.QS_STEP] = word(pb.step, f["QY"])
    u = lambda x: np.int64(word(x, f["QU"]))
    du, ovf = qp_first_move(
        qs,
        qq.prm,
        p,
        qq.design.n_iter,
        u(pb.u_prev),
        u(pb.du_max),
        u(pb.u_max),
        np.int64(word(pb.sp, f["QY"])),
        0,
    )
    return du / 2.0 ** f["QU"], int(ovf), qq.to_float(qs)


_ROWS = {"th": Q.QS_TH, "tl": Q.QS_TL, "ubh": Q.QS_UBH, "ubl": Q.QS_UBL}


def extreme_problems(cfg, n: int, seed: int):
    """Periods at the edges of what the step can hand the solver: row errors up to the
    operating range plus the largest correction (``QpDesign.row_error_dps``: the
    correction scalar at its clamp, as at the rocking start), the corrected free response
    and the set-point at their edges, every sign pattern a random draw of corners gives."""
    rng = np.random.default_rng(seed)
    q = qp_problem(cfg, cfg.controller.qp_iterations)
    p, R, e = cfg.controller.p, q.range_dps, q.row_error_dps
    fs = cfg.firmware.rate_fullscale_dps
    u_max, du_max = model.limits(cfg)
    corner = lambda a: (
        a * rng.choice([-1.0, 1.0], p) * rng.choice([1.0, 0.5, 0.0], p, p=[0.6, 0.2, 0.2])
    )
    return [
        Problem(
            rc=corner(e),
            fc=corner(fs + e),
            sp=float(rng.choice([-1.0, 1.0]) * R / 2),
            step=float(rng.choice([-1.0, 1.0]) * R),
            u_prev=float(rng.choice([-u_max, 0.0, u_max])),
            du_max=du_max,
            u_max=u_max,
        )
        for _ in range(n)
    ]


@pytest.mark.parametrize("envelope", ["none", "step"])
@pytest.mark.parametrize("p", [1, 6, 16])
def test_no_word_saturates_for_any_row_error_the_step_allows(p, envelope):
    """The formats hold the row errors the correction makes on top of the operating range
    (sized for the range alone, the unconstrained moves saturated 114 times in the
    paper's rocking starts)."""
    cfg = cfg_for(p, envelope)
    qq = qp_words(cfg)
    assert qq.design.row_error_dps > qq.design.range_dps  # the correction is on
    for pb in extreme_problems(cfg, 40, seed=50 + p):
        assert _solve_fixed(qq, pb)[1] == 0, pb


@pytest.mark.parametrize("p", [1, 6])
def test_the_a_posteriori_certificate_bounds_the_true_error(p):
    """For the fixed-point and the float64 results: the duality gap bounds the plan's
    suboptimality against DAQP's optimum, and its first move is within the bound."""
    cfg = cfg_for(p)
    q = qp_problem(cfg, cfg.controller.qp_iterations)
    qq = qp_words(cfg)
    for pb in problems(cfg, 12, seed=30 + p):
        z, value, _ = exact(q, pb)
        _, ovf, words = _solve_fixed(qq, pb)
        assert ovf == 0
        _, y_f, qs = _solve_float(q, pb, np.zeros(Q.GROUPS * p))
        float_words = {
            "zu": qs[Q.QS_ZU : Q.QS_ZU + p],
            **{
                k: qs[at : at + Q.ROWS_MAX].reshape(Q.GROUPS, P_MAX)[:, :p]
                for k, at in _ROWS.items()
            },
            "y": y_f,
        }
        for w, step in ((words, qq.step), (float_words, q.step)):
            post = posterior(q, w, pb.u_prev, pb.du_max, pb.u_max, step)
            plan = feasible_plan(
                w["zu"] - q.Hinv @ ((q.A * q.scale[:, None]).T @ np.ravel(w["y"])),
                pb.u_prev,
                pb.du_max,
                pb.u_max,
            )
            # the problem the words state is this period's up to their rounding
            slack = 1e-6 * (1 + abs(value)) + 1e-3 * math.sqrt(abs(value) + 1)
            assert post["gap"] + slack >= 0.0
            assert abs(plan[0] - z[0]) <= post["first_move_code"] + 1.0


@pytest.mark.parametrize("p", [1, 6])
def test_the_a_priori_certificate_holds(p):
    """Cold-started, exact arithmetic: the measured dual gap after N iterations is within
    the certificate's bound."""
    cfg = cfg_for(p)
    q = qp_problem(cfg, cfg.controller.qp_iterations)
    cert = certificate(q)
    assert cert["valid"]
    worst = 0.0
    for pb in problems(cfg, 30, seed=40 + p):
        _, value, _ = exact(q, pb)
        _, _, dual = fista(q, pb, np.zeros(Q.GROUPS * p), q.n_iter)
        worst = max(worst, value - dual)
    assert worst <= cert["dual_gap"]


def test_a_step_above_one_over_l_is_not_certified():
    cfg = cfg_for(1)
    q = qp_problem(cfg, cfg.controller.qp_iterations)
    assert certificate(q, step=q.step)["valid"]
    assert not certificate(q, step=q.step * (1 + 1e-12))["valid"]


@pytest.mark.parametrize(
    "flags",
    [
        {"controller.p": p, "controller.lam": lam, "controller.alpha": alpha}
        for p in (1, 3, 6, 11, 16)
        for lam in (2e-6, 1e-3)
        for alpha in (0.3, 0.73)
    ],
    ids=str,
)
def test_the_quantised_step_size_is_certified(flags):
    """The fixed point's step is rounded down, so the certificate holds for every design
    (rounding it to nearest fails some of these)."""
    qq = qp_words(cfg_for(1, **flags))
    assert qq.certificate["valid"], qq.certificate
    assert qq.prm[Q.QP_STEP] / 2.0 ** qq.fracs["step"] * qq.design.lipschitz <= 1.0
