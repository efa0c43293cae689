"""The Numba float64 reference against the slow GPC of tests/slow_gpc.py."""

from __future__ import annotations

import numpy as np
import pytest

from gpcemu.core import model
from gpcemu.core.config import eps_weights, q_weights, resolve
from gpcemu.core.model import reference_params
from gpcemu.core.simulate import simulate
from gpcemu_emulator.ideal_plant import zoh_matrices
from gpcemu_firmware import layout as L
from gpcemu_firmware.gpc_step_f64 import gpc_step_f64, new_state
from gpcemu_testing.slow_gpc import SlowGpc


def slow_for(cfg):
    num, den = model.prediction_model(cfg)
    c = cfg.controller
    u_max, du_max = model.limits(cfg)
    return SlowGpc(
        den,
        num,
        c.p,
        c.lam,
        c.alpha,
        q_weights(c),
        eps_weights(c),
        c.correction,
        u_max,
        du_max,
        c.error_limit_dps,
        cfg.firmware.rate_fullscale_dps,
        c.error_reference,
    )


CASES = [
    ("proposed", []),
    ("conventional", []),
    ("eps1.7", []),
    ("conventional", ["controller.correction='current'"]),
    ("conventional", ["controller.correction='weighted'"]),
    ("proposed", ["controller.error_reference='model'"]),
    ("proposed", ["controller.p=16"]),
    ("proposed", ["controller.p=1"]),
    ("proposed", ["model.discretization='zoh'"]),
]


@pytest.mark.parametrize("preset,sets", CASES)
def test_reference_equals_slow_gpc_open_loop(preset, sets):
    """Random measured rates (clamps and large errors included) into both."""
    cfg = resolve(preset, overrides=sets)
    prm, st, slow = reference_params(cfg), new_state(), slow_for(cfg)
    rng = np.random.default_rng(1)
    for n in range(400):
        y = float(rng.normal(0, 50 if n % 100 < 50 else 0.5)) * (30 if n % 97 == 0 else 1)
        sp = float(rng.choice([0.0, 5.0, -300.0, 2000.0]))
        gpc_step_f64(st, prm, y, sp)
        u = slow.step(y, sp)
        assert st[L.ST_U] == pytest.approx(u, abs=1e-6 * max(1.0, abs(u)))
        assert st[L.ST_PRED] == pytest.approx(slow.pred, rel=1e-9, abs=1e-9)


@pytest.mark.parametrize("preset,sets", CASES[:5])
def test_reference_equals_slow_gpc_closed_loop(preset, sets):
    """The compiled loop's code trace equals the slow GPC run against the same plant."""
    cfg = resolve(preset, overrides=sets + ["scenario.duration_s=0.15", "sim.plant='ideal'"])
    run = simulate(cfg)
    ad, bd = zoh_matrices(*model.plant_tf(cfg), cfg.sim.ts_s)
    slow, x = slow_for(cfg), np.zeros(2)
    for n in range(run.t_s.size):
        u = slow.step(x[0], run.rate_ref_dps[n])
        code = np.floor(u + 0.5)
        assert run.code[n] == code, n
        x = ad @ x + bd * code
