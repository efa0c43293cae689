"""The paper's claims on the emulated fixed-point loop, and the report itself.

Where the emulation does not confirm a claim (the overshoot of `proposed`), the report
says so; no test here is bent to agree."""

from __future__ import annotations

import json

import pytest

from gpcemu.experiments.paper_cases import experiments, run_case


@pytest.fixture(scope="module")
def exps():
    out = {}
    for e in experiments():
        if e.key in ("fig9", "fig10"):
            continue
        for c in e.cases:
            run_case(c)
        out[e.key] = e
    return out


def settle(case):
    return case.fixed.metrics["settling_time_2pct_ms"]


def test_integral_correction_settles_fastest_with_objective_3(exps):
    by = {c.label: c for c in exps["fig3"].cases}
    for other in ("none", "[28] current", "[29] weighted"):
        assert settle(by["integral"]) < settle(by[other]), other
    for c in by.values():
        assert c.fixed.metrics["overflows"] == 0


def test_proposed_settles_faster_than_conventional(exps):
    by = {c.label: c for c in exps["fig4"].cases}
    assert settle(by["proposed"]) < settle(by["conventional"])
    assert (
        by["proposed"].fixed.metrics["settling_time_5pct_ms"]
        < by["conventional"].fixed.metrics["settling_time_5pct_ms"]
    )


@pytest.mark.parametrize("key", ["rock_2deg_1hz", "rock_5deg_1hz", "rock_2deg_2hz"])
def test_rocking_fluctuation_is_lowest_for_proposed(exps, key):
    amp = {c.label: c.fixed.metrics["rate_amplitude_dps"] for c in exps[key].cases}
    assert amp["proposed"] < amp["eps1.7"] and amp["proposed"] < amp["conventional"]


def test_the_envelope_meets_its_floors_on_figure_8(exps):
    """The constrained controller with the envelope, fixed point on the emulated loop:
    overshoot at most 2 % at every inertia, and at 3x settling within 0.6 of the clamp's
    with a lower ITSE; input bounds alone change little (the first move saturates)."""
    by = {c.label: c.fixed.metrics for c in exps["fig8"].cases}
    for f in (0.5, 1.0, 1.5, 2.0, 3.0, 4.0):
        assert by[f"proposed qp envelope J x{f:g}"]["overshoot_pct"] <= 2.0, f
    env, clamp = by["proposed qp envelope J x3"], by["proposed J x3"]
    assert env["settling_time_2pct_ms"] <= 0.6 * clamp["settling_time_2pct_ms"]
    assert env["itse"] < clamp["itse"]
    inputs = by["proposed qp inputs J x3"]
    assert inputs["overshoot_pct"] == pytest.approx(clamp["overshoot_pct"], abs=1.0)


def test_every_inertia_settles_and_keeps_the_code_in_range(exps):
    assert len({c.sets[0] for c in exps["fig8"].cases}) >= 5
    for c in exps["fig8"].cases:
        m = c.fixed.metrics
        assert m["settling_time_2pct_ms"] is not None and m["settling_time_2pct_ms"] < 250, c.label
        assert m["code_peak"] <= 12000 and m["overflows"] == 0


def test_no_constrained_run_saturates_a_word(exps):
    """Every constrained run of the paper, the rocking starts included (a jump of the base
    rate corrected by up to max eps_j times the clamped correction: the formats sized for
    the operating range alone saturated there, 114 times), in both arithmetics' loops:
    no 32-bit saturation in the Q-format step, and its code near the float64 reference's."""
    runs = [c for e in exps.values() for c in e.cases if "qp" in c.label]
    assert len(runs) == 20 and any("rock" in e.key for e in exps.values())
    for c in runs:
        assert c.fixed.metrics["overflows"] == 0, c.label
        assert abs(c.fixed.code - c.ref.code).max() <= 100, c.label


@pytest.mark.slow
def test_gpcemu_paper_writes_the_report_from_its_runs(cli, tmp_path):
    out = tmp_path / "paper"
    r = cli("paper", "--out", str(out))
    assert r.returncode == 0, r.stderr
    assert r.stderr.count("[") >= 9  # a progress line per experiment
    report = (out / "report.md").read_text()
    data = json.loads((out / "paper.json").read_text())
    keys = [e["key"] for e in data["experiments"]]
    assert keys == [
        "fig3",
        "fig4",
        "rock_2deg_1hz",
        "rock_5deg_1hz",
        "rock_2deg_2hz",
        "fig8",
        "fig9",
        "fig10",
    ]
    for e in data["experiments"]:
        assert (out / f"{e['key']}.png").read_bytes()[:4] == b"\x89PNG"
        for run in e["runs"]:
            assert run["config"]["sim"]["plant"] == "emulated"
            assert run["config"]["sim"]["controller"] == "fixed"
    prop = next(r for r in data["experiments"][1]["runs"] if r["label"] == "proposed")
    assert f"| proposed | {prop['metrics_fixed']['settling_time_2pct_ms']:.4g} |" in report
    claims = report.split("## The paper's claims")[1].split("\n## ")[0]
    verdicts = [line for line in claims.splitlines() if line.startswith("- Fig.")]
    assert len(verdicts) == 7
    assert all(": confirmed" in v or ": NOT confirmed" in v for v in verdicts)
    constrained = [line for line in claims.splitlines() if line.startswith("- Constrained")]
    assert len(constrained) == 6
    assert "(floor 2 %: met)" in claims and "(floor 0.6: met)" in claims
    # the certificate in every period, said as it is (the rocking starts are not certified)
    cert = next(line for line in constrained if "a posteriori certificate" in line)
    assert "floor: every period, NOT met" in cert and cert.count("periods over 20 runs") == 3
    assert "lost" in report
    for e in data["experiments"]:  # the float32 column: every run, the constrained ones too
        for run in e["runs"]:
            assert set(run["metrics_float32"]) == set(run["metrics_fixed"]), run["label"]
    assert "| settling_time_2pct_ms (fixed) | (float64) | (float32) |" in report
    arith = data["fixed_against_float32"]
    assert arith["comparison"]["runs"] == sum(len(e["runs"]) for e in data["experiments"])
    section = report.split("## Fixed point against single precision")[1].split("\n## ")[0]
    for firmware in ("fixed", "f32"):
        m = arith["comparison"][firmware]
        assert 0 < m["rms_code_diff"] <= m["max_code_diff"]
        assert f"| {m['max_code_diff']:.0f} | {m['where']} | {m['rms_code_diff']:.4g} |" in section
