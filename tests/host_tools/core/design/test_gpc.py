"""Design: discretisation, model, G, F, H and k against independent computations."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from gpcemu.core import model
from gpcemu.core.config import resolve
from gpcemu.core.design.gpc import design_gpc, discretize, free_response_matrices, step_response
from gpcemu.core.model import design, discrete_plant, prediction_model
from gpcemu_testing.slow_gpc import simulate_model


def sig4(x: float) -> float:
    return float(f"{x:.4g}")


def test_bilinear_reproduces_eq24():
    num, den = discrete_plant(resolve())
    assert [sig4(c * 1e6) for c in num] == [6.545, 13.09, 6.545]
    assert [sig4(c) for c in den] == [1.0, -1.629, 0.6292]


def test_zoh_matches_exact_step_samples():
    """ZOH: the discrete step response equals the continuous one at the samples."""
    from gpcemu_emulator.ideal_plant import zoh_matrices

    num, den = discretize(0.05358, 0.001667, 0.7588, 1e-3, "zoh")
    g = step_response(np.array(den), np.array(num), 50)
    ad, bd = zoh_matrices(0.05358, 0.001667, 0.7588, 1e-3)
    x, ys = np.zeros(2), []
    for _ in range(50):
        x = ad @ x + bd
        ys.append(x[0])
    np.testing.assert_allclose(g, ys, rtol=1e-9)


def test_prediction_model_is_eq25_and_unstable():
    num, den = prediction_model(resolve())
    assert [sig4(c) for c in den] == [1.0, -1.873, 0.7236]
    assert [sig4(c * 1e6) for c in num] == [6.545, 13.09, 6.545]
    roots = np.sort(np.abs(np.roots(den)))
    assert roots[-1] > 1.3  # open-loop unstable, as docs/paper-notes.md says
    d = design(resolve())
    assert np.all(np.isfinite(d.k)) and d.k.shape == (6,)


def random_model(rng, na, nb):
    roots = rng.uniform(0.3, 1.4, na) * rng.choice([-1, 1], na)
    a = np.real(np.poly(roots))
    b = rng.uniform(0.1, 2.0, nb + 1) * 1e-3
    return a, b


@pytest.mark.parametrize("na,nb,p", [(1, 0, 1), (2, 2, 6), (3, 3, 16), (1, 3, 9), (3, 1, 4)])
def test_G_F_H_k_against_direct_simulation(na, nb, p):
    rng = np.random.default_rng(na * 100 + nb * 10 + p)
    a, b = random_model(rng, na, nb)
    q = rng.uniform(0.5, 2.0, p)
    lam = 1e-7
    d = design_gpc(a, b, p, lam, 0.7, q, np.ones(p), "integral")
    # G: the response to a unit increment at future step i, zero history
    G = np.column_stack(
        [simulate_model(a, b, np.zeros(na + 1), np.zeros(nb), np.eye(p)[i], p) for i in range(p)]
    )
    np.testing.assert_allclose(d.G, G, rtol=1e-12, atol=1e-18)
    # free response: forward run with zero future increments, random history
    for _ in range(5):
        yh, duh = rng.normal(size=na + 1), rng.normal(size=nb) * 100
        free = simulate_model(a, b, yh, duh, np.zeros(p), p)
        np.testing.assert_allclose(d.F @ yh + d.H @ duh, free, rtol=1e-9, atol=1e-9)
    # k: regularised weighted least squares solved as an augmented lstsq problem
    sq = np.sqrt(q)
    A = np.vstack([sq[:, None] * G, np.sqrt(lam) * np.eye(p)])
    B = np.vstack([np.diag(sq), np.zeros((p, p))])
    K = np.linalg.lstsq(A, B, rcond=None)[0]
    np.testing.assert_allclose(d.k, K[0], rtol=1e-6)


def test_step_response_first_term_is_b0():
    assert step_response(np.array([1.0, -1.873, 0.7236]), np.array([6.5e-6, 1e-5]), 1)[0] == 6.5e-6


def test_free_response_shapes_for_orders():
    for na in (1, 2, 3):
        for nb in (0, 1, 2, 3):
            F, H = free_response_matrices(np.r_[1.0, np.full(na, -0.2)], np.ones(nb + 1), 5)
            assert F.shape == (5, na + 1) and H.shape == (5, nb)


def test_correction_weights():
    """kc and c1 per mode: current = sum k and 1; weighted/integral = k.eps and eps_1."""
    c = resolve().controller
    num, den = prediction_model(resolve())
    eps = 1 + 3.4 * np.arange(6)
    for mode, kc, c1 in (("none", 0.0, 0.0),):
        d = design_gpc(den, num, 6, c.lam, c.alpha, np.ones(6), eps, mode)
        assert (d.kc, d.c1) == (kc, c1)
    d = design_gpc(den, num, 6, c.lam, c.alpha, np.ones(6), eps, "current")
    assert d.kc == pytest.approx(d.k.sum()) and d.c1 == 1.0
    d = design_gpc(den, num, 6, c.lam, c.alpha, np.ones(6), eps, "integral")
    assert d.kc == pytest.approx(d.k @ eps) and d.c1 == eps[0]


def test_the_design_is_computed_once_per_distinct_design():
    from gpcemu.core.config import resolve

    a = model.design(resolve(flags={"scenario.name": "rocking"}))
    b = model.design(resolve(flags={"scenario.name": "step", "sim.controller": "fixed"}))
    c = model.design(resolve(overrides=["controller.alpha=0.8"]))
    assert a is b and a is not c and c.alpha == 0.8
    with pytest.raises(ValueError):
        a.k[0] = 1.0  # shared, so read-only


@pytest.mark.parametrize("method", ["bilinear", "zoh"])
def test_discretisation_is_scipys_bit_for_bit(method):
    """The numpy discretisation (no scipy.signal import on the simulate path) gives
    scipy.signal.cont2discrete's bits on random plants and periods."""
    from scipy.signal import cont2discrete

    from gpcemu.core.design.gpc import _cont2discrete

    rng = np.random.default_rng(7)
    for _ in range(500):
        k, a2 = rng.uniform(1e-3, 10), 10 ** rng.uniform(-5, -1)
        a1, dt = 10 ** rng.uniform(-2, 1), 10 ** rng.uniform(-4, -2)
        res: Any = cont2discrete(([k], [a2, a1, 1.0]), dt, method=method)
        num, den = res[0], res[1]
        n2, d2 = _cont2discrete(k, a2, a1, dt, method)
        assert np.array_equal(num, n2) and np.array_equal(den, d2)
