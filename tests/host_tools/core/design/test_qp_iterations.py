"""The constrained step's iteration count as the quantiser chooses it: the fewest that
certify the rate tolerance over the design run, the design's and not the run's, and a
tolerance nothing certifies refused."""

from __future__ import annotations

import pytest

from gpcemu.core.config import resolve, with_values
from gpcemu.core.design.qp_check import replay_ideal
from gpcemu.core.design.quantize import QuantizeError
from gpcemu.core.qp_count import design_run, iterations
from gpcemu.core.simulate import simulate
from gpcemu_testing.designs import ideal_run, q_words, qp_words

QP = {"controller.constraints": "qp", "controller.envelope": "step"}


def certified_dps(cfg, n: int) -> float:
    """The worst certified predicted-rate distance over the design run with N = n, by
    the public path (the count set as a key)."""
    run = with_values(design_run(cfg), {"controller.qp_iterations": n})
    qz = q_words(run)
    return replay_ideal(ideal_run(run), qz, qp_words(run, qz))["rate_dps"]


@pytest.mark.parametrize("tol", [0.1, 0.3])
def test_the_chosen_count_is_the_fewest_that_certifies_the_tolerance(tol):
    cfg = resolve("proposed", flags={**QP, "controller.qp_rate_tol_dps": tol})
    n = iterations(cfg)
    assert certified_dps(cfg, n) <= tol
    assert all(certified_dps(cfg, m) > tol for m in range(1, n))


def test_the_count_is_the_designs_not_the_run_under_test():
    """The plant's inertia, the scenario and the loop do not move N; the run reports it."""
    base = resolve("proposed", flags=QP)
    n = iterations(base)
    for flags in (
        {"plant.inertia_factor": 3.0},
        {"scenario.name": "rocking"},
        {"sim.plant": "emulated", "sim.controller": "float"},
    ):
        assert iterations(with_values(base, flags)) == n
    r = simulate(with_values(base, {"sim.controller": "fixed", "plant.inertia_factor": 3.0}))
    assert r.metrics["qp_iterations"] == n


def test_a_set_count_is_kept():
    cfg = resolve("proposed", flags={**QP, "controller.qp_iterations": 5})
    assert iterations(cfg) == 5
    assert qp_words(cfg).design.n_iter == 5


def test_a_tolerance_no_count_certifies_is_refused(cli):
    r = cli(
        "quantize",
        "--set",
        "controller.constraints=qp",
        "--set",
        "controller.envelope=step",
        "--set",
        "controller.qp_rate_tol_dps=0.01",
    )
    assert r.returncode == 2 and r.stdout == ""
    line = r.stderr.strip()
    assert "\n" not in line and "controller.qp_rate_tol_dps = 0.01" in line, line


def test_a_refusal_names_the_best_count_of_every_whole_replay():
    """The search stops each N's replay at its first period beyond the tolerance; the
    refusal's best N and its bound are still those of the whole replays (the least
    worst bound, the smaller N on a tie), checked against all 64 replayed whole."""
    from gpcemu_firmware.qp_layout import N_MAX

    cfg = resolve("proposed", flags={**QP, "controller.qp_rate_tol_dps": 0.01})
    whole = min((certified_dps(cfg, n), n) for n in range(1, N_MAX + 1))
    with pytest.raises(QuantizeError) as e:
        iterations(cfg)
    assert f"(the best, N = {whole[1]}, certifies {whole[0]:.3g} deg/s)" in str(e.value)
