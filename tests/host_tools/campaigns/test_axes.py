"""Axes of a sweep: parsing, the product, the samples, the seeds."""

from __future__ import annotations

import pytest

from gpcemu.campaigns.axes import (
    SweepSpec,
    grid_axis,
    read_sweep_file,
    run_seed,
    runs_of,
    sampled_axis,
)
from gpcemu.output.errors import ConfigError


def test_grid_list_and_linear_range():
    assert grid_axis("plant.inertia_factor=0.5,1,2").values == (0.5, 1, 2)
    a = grid_axis("controller.alpha=0.5:0.9:5")
    assert a.values == pytest.approx((0.5, 0.6, 0.7, 0.8, 0.9))
    assert grid_axis("controller.p=4:16:4").values == (4, 8, 12, 16)
    assert grid_axis("controller.correction='none',integral").values == ("none", "integral")


@pytest.mark.parametrize(
    "text, words",
    [
        ("plant.nope=1,2", "'plant.nope' is not a config key"),
        ("controller.q=1,2", "is a list"),
        ("controller.p=4:16:6", "non-integer values"),
        ("controller.alpha=0.5:0.9:1", "has 1 points"),
        ("controller.alpha", "KEY=VALUES"),
        ("controller.alpha=0.5,,0.7", "empty value"),
    ],
)
def test_bad_grid_axes_name_the_problem(text, words):
    with pytest.raises(ConfigError, match=words):
        grid_axis(text)


def test_product_order_and_seeds():
    spec = SweepSpec(
        grid=[grid_axis("plant.inertia_factor=0.5,1"), grid_axis("controller.alpha=0.6,0.7,0.8")],
        seeds=2,
        base_seed=7,
    )
    runs = runs_of(spec)
    assert len(runs) == 12
    assert [r.index for r in runs] == list(range(12))
    assert runs[2].values == {"plant.inertia_factor": 0.5, "controller.alpha": 0.7}
    assert (runs[2].point, runs[2].repeat) == (1, 0)
    assert runs[3].values == runs[2].values and runs[3].repeat == 1
    seeds = [r.seed for r in runs]
    assert len(set(seeds)) == 12  # independent streams
    assert seeds == [run_seed(7, i) for i in range(12)]  # from (base, index) alone
    assert run_seed(8, 0) != run_seed(7, 0)
    assert all(r.seed is None for r in runs_of(SweepSpec(grid=spec.grid)))


@pytest.mark.parametrize("sampler", ["lhs", "random", "sobol"])
def test_samples_stay_in_range_and_repeat(sampler):
    spec = SweepSpec(
        sampled=[sampled_axis("controller.lam=1e-7:1e-5"), sampled_axis("controller.p=4:8")],
        samples=16,
        sampler=sampler,
        base_seed=3,
    )
    a, b = runs_of(spec), runs_of(spec)
    assert [r.values for r in a] == [r.values for r in b]
    lam = [r.values["controller.lam"] for r in a]
    p = [r.values["controller.p"] for r in a]
    assert all(1e-7 <= x <= 1e-5 for x in lam) and all(
        isinstance(x, int) and 4 <= x <= 8 for x in p
    )
    if sampler == "lhs":  # one sample in each of the 16 strata of every axis
        assert sorted(int((x - 1e-7) / (1e-5 - 1e-7) * 16) for x in lam) == list(range(16))
    assert len(set(p)) == 5


def test_sweep_refusals():
    with pytest.raises(ConfigError, match="needs an axis"):
        runs_of(SweepSpec())
    with pytest.raises(ConfigError, match="swept twice"):
        runs_of(SweepSpec(grid=[grid_axis("controller.p=4,5"), grid_axis("controller.p=6,7")]))
    with pytest.raises(ConfigError, match="--samples"):
        runs_of(SweepSpec(sampled=[sampled_axis("controller.lam=0:1")]))
    with pytest.raises(ConfigError, match="lo < hi"):
        sampled_axis("controller.lam=1:0")
    with pytest.raises(ConfigError, match="at most"):
        runs_of(
            SweepSpec(
                grid=[grid_axis("controller.alpha=0.1:0.9:1000")] * 1
                + [grid_axis("plant.inertia_factor=0.1:9:1001")]
            )
        )


def test_sweep_file(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text(
        '[grid]\nplant.inertia_factor = [0.5, 2.0]\n'
        '"controller.alpha" = {start = 0.6, stop = 0.8, num = 3}\n'
        '[samples]\nn = 4\nmethod = "random"\n"controller.lam" = [1e-7, 1e-6]\n'
        "[seeds]\nn = 2\nbase = 5\n"
    )
    spec = read_sweep_file(str(f))
    assert [a.key for a in spec.grid] == ["plant.inertia_factor", "controller.alpha"]
    assert spec.samples == 4 and spec.sampler == "random" and spec.seeds == 2
    assert len(runs_of(spec)) == 2 * 3 * 4 * 2
    f.write_text("[grids]\nx = 1\n")
    with pytest.raises(ConfigError, match="section 'grids'"):
        read_sweep_file(str(f))
