"""The tune's report on the paper's experiments: a case the tuned parameters are refused
for is said, and the rest of the report stands."""

from __future__ import annotations

from types import SimpleNamespace as NS

from gpcemu.campaigns.objective import Problem
from gpcemu.campaigns.tune_report import _paper, report
from gpcemu.core.config import resolve
from gpcemu.experiments.paper_cases import experiments


def test_a_case_the_tuned_parameters_are_refused_for_is_said_and_the_report_stands():
    """A tuned design whose constrained companion no iteration count certifies (the
    quantiser refuses it, exit 2) ended the whole tune at its report, every trial done."""
    fig4 = next(e for e in experiments() if e.key == "fig4")
    fig4.cases = [c for c in fig4.cases if c.label in ("proposed", "proposed qp envelope")]
    tuned = {"controller.qp_rate_tol_dps": 1e-9}  # no N up to 64 certifies it
    rows = _paper(tuned, [fig4])
    cases = {r["case"] for r in rows}
    assert cases == {"proposed", "proposed qp envelope"}
    refused = {r["case"] for r in rows if "tuned_refused" in r}
    assert refused == {"proposed qp envelope"}
    assert all("qp_rate_tol_dps" in r["tuned_refused"] for r in rows if "tuned_refused" in r)
    clamp = [r for r in rows if r["case"] == "proposed"]
    assert all(r["tuned"] == r["proposed"] for r in clamp)  # the key is the QP's alone
    trial = NS(value=1.0, user_attrs={"conditions": []})
    problem = Problem(resolve("proposed"), conditions=[], objective=[(1.0, "itse")])
    md = report(problem, trial, trial, {}, tuned, [fig4])["markdown"]
    assert "| fig4 | proposed qp envelope | settling_time_2pct_ms |" in md
    assert md.count("| refused |") == sum("tuned_refused" in r for r in rows)
    assert "- fig4 / proposed qp envelope: controller.qp_rate_tol_dps" in md
