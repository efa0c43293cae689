"""``gpcemu quantize``: the Q-format table of the fixed-point firmware."""

from __future__ import annotations

from typing import TYPE_CHECKING

from gpcemu.cli import options as o
from gpcemu.output import strict_json
from gpcemu.output.errors import InvariantError

if TYPE_CHECKING:
    from gpcemu.core.plan import Plan

HELP = "the Q-format table of the fixed-point firmware"
OPTIONS = (*o.COMMON, "--check-steps")


def run(args) -> int:
    from gpcemu.core.config import resolve
    from gpcemu.core.plan import plan_fixed, rules  # at run: the rules load the design

    cfg = rules(resolve(args.preset, args.config, args.overrides))
    tab = _report(cfg, plan_fixed(cfg), args.check_steps)
    if args.json:
        print(strict_json.dumps({"config": cfg.to_dict(), "quantization": tab}))
        return 0
    _print_formats(cfg, tab)
    _print_bounds(tab)
    if "constrained" in tab:
        _print_constrained(tab["constrained"])
    return 0


def _report(cfg, fixed: Plan, check_steps: int) -> dict:
    """The quantisation report of the Q-format plan ``fixed``: formats, bounds, the PWM
    map, the observed errors over ``check_steps`` steps (0: none), the constrained step."""
    from gpcemu.core.build import pwm_map_table
    from gpcemu.core.design.float32_bound import step_bound
    from gpcemu.core.design.quantize import error_bound, table

    qz, d, fw = fixed.q_format()[0], fixed.design, fixed.firmware
    tab = table(qz)
    tab["error_bound"] = error_bound(qz, d, fw)
    tab["error_bound_float32"] = step_bound(d, fw)
    tab["pwm_map"] = pwm_map_table(cfg)
    if check_steps:
        from gpcemu.core.design.bound_check import observed_error, observed_f32_error
        from gpcemu.core.design.pack import reference_of

        fprm = reference_of(d, fw)
        tab["observed_error"] = observed_error(fprm, qz, check_steps)
        tab["observed_error_float32"] = observed_f32_error(fprm, check_steps)
    if cfg.controller.constraints == "qp":
        tab["constrained"] = _constrained(fixed)
    return tab


def _print_formats(cfg, tab: dict) -> None:
    """The report's formats: the words, the constants, the signals, shifts, accumulator."""
    c = cfg.controller
    print(
        f"gpcemu quantize: correction {c.correction}, p={c.p}; rate format {tab['rate_format']}"
        f", row-error format {tab['row_error_format']}, code format {tab['code_format']}"
    )
    print(
        f"  {'constant':<8} {'n':>3} {'largest value':>15} {'format':>6} {'stored':>12}"
        f" {'max abs err':>11} {'max rel err':>11}"
    )
    for r in tab["constants"]:
        print(
            f"  {r['name']:<8} {r['n']:>3} {r['value']:>15.8g} {r['q']:>6} {r['stored']:>12}"
            f" {r['abs_err']:>11.3g} {r['rel_err']:>11.3g}"
        )
    print(f"  {'signal':<9} {'range':>14} {'format':>6} {'LSB':>12} unit")
    for r in tab["signals"]:
        print(
            f"  {r['name']:<9} {'+-' + format(r['range'], '.6g'):>14} {r['q']:>6}"
            f" {r['lsb']:>12.4g} {r['unit']}"
        )
    print("  shifts: " + ", ".join(f"{k} {v}" for k, v in tab["shifts"].items()))
    print(
        "  64-bit accumulator use (bound / 2^63): "
        + ", ".join(f"{k} {v:.3g}" for k, v in tab["accumulator_use"].items())
    )


def _print_bounds(tab: dict) -> None:
    """The report's error bounds, the PWM map, the observed errors."""
    b = tab["error_bound"]
    print(
        f"  per-step bound, firmware vs float64 reference from the same state: "
        f"{b['u_code']:.4g} code internal, {b['code']:.0f} code at the output"
    )
    b32 = tab["error_bound_float32"]
    print(
        f"  per-step bound, float32 firmware vs float64 reference from the same state "
        f"(2^-24 per rounding, terms up to {b32['magnitude']:.3g} code at the limits): "
        f"{b32['u_code']:.4g} code internal, {b32['code']:.0f} code at the output"
    )
    pm = tab["pwm_map"]
    print(
        f"  PWM compare map: CMPA = clamp(({pm['offset']} - sat16(code) * {pm['gain']}) >>> "
        f"{pm['shift']}, 0, {pm['tbprd']}), {pm['acc_bits']}-bit accumulator; "
        + (
            "exact (the rational ideal for every code)"
            if pm["exact"]
            else f"worst {pm['worst_ticks']} tick ({pm['worst_volts']:.3g} V) from the rational "
            f"ideal {pm['ideal_ticks_per_code']}"
        )
    )
    if "observed_error" in tab:
        o = tab["observed_error"]
        print(
            f"  observed over {o['steps']} steps (half from adversarial states): "
            f"{o['u_code']:.4g} code internal "
            f"({o['u_code'] / b['u_code']:.2f} of the bound), {o['code']:.0f} code at the output"
        )
        o = tab["observed_error_float32"]
        print(
            f"  float32 observed over {o['steps']} steps (half from adversarial states): "
            f"{o['u_code']:.4g} code internal "
            f"({o['u_code'] / b32['u_code']:.3f} of the bound; each step within its running "
            f"bound, at most {o['worst_of_running']:.2f} of it), {o['code']:.0f} code at the "
            "output"
        )


def _constrained(fixed: Plan) -> dict:
    """The constrained step's formats, solver and certificates, and the a posteriori
    certificate measured over the configured run (fixed point, as configured's plant)."""
    from gpcemu.core.design.qp import certificate
    from gpcemu.core.design.qp_check import observed
    from gpcemu.core.simulate import simulate

    cfg = fixed.cfg
    qz, qq = fixed.q_format()
    if qq is None:
        raise InvariantError("the constrained step's report of a clamp step's plan")
    q = qq.design
    run = simulate(fixed)
    meas = observed(qz, qq, qz.rate_to_q(run.rate_meas_dps), qz.rate_to_q(run.rate_ref_dps))
    return {
        "iterations": q.n_iter,
        "iterations_chosen": cfg.controller.qp_iterations == 0,
        "rate_tol_dps": cfg.controller.qp_rate_tol_dps,
        "lipschitz": q.lipschitz,
        "step": qq.certificate["step"],
        "formats": {k: f"Q{v}" for k, v in qq.formats.items()},
        "constants": {k: f"Q{v}" for k, v in qq.fracs.items()},
        "shifts": qq.shifts,
        "multiplier_bound_hard": q.ub_hard,
        "multiplier_bound_soft": float(q.ub_soft.max()),
        "gradient_error": qq.grad_err,
        "a_priori_exact": certificate(q),
        "a_priori_fixed": qq.certificate,
        "observed": {"scenario": cfg.scenario.name, "plant": cfg.sim.plant, **meas},
    }


def _print_constrained(c: dict) -> None:
    ex, fx, ob = c["a_priori_exact"], c["a_priori_fixed"], c["observed"]
    how = (
        f"the fewest that certify predicted rates within {c['rate_tol_dps']:g} deg/s over "
        "the design step"
        if c["iterations_chosen"]
        else "controller.qp_iterations"
    )
    print(
        f"  constrained step: GPAD, N = {c['iterations']} iterations ({how}), "
        f"L = {c['lipschitz']:.6g}, step {c['step']:.6g} "
        f"(at most 1/L: {'yes' if fx['valid'] else 'NO'})"
    )
    print("  formats: " + ", ".join(f"{k} {v}" for k, v in c["formats"].items()))
    print("  constants: " + ", ".join(f"{k} {v}" for k, v in c["constants"].items()))
    print("  shifts: " + ", ".join(f"{k} {v}" for k, v in c["shifts"].items()))
    print(
        f"  multipliers within +-{c['multiplier_bound_hard']:.6g} (hard rows), "
        f"+-{c['multiplier_bound_soft']:.6g} (rate rows); fixed-point gradient error "
        f"<= {c['gradient_error']:.3g}"
    )
    for name, b in (("exact arithmetic", ex), ("fixed point", fx)):
        print(
            f"  a priori after N, {name}, rows within +-{b['range_dps']:g} deg/s: dual gap "
            f"<= {b['dual_gap']:.3g}, first move within {b['first_move_code']:.3g} code, "
            f"predicted rates within {b['rate_dps']:.3g} deg/s of the optimum"
        )
    print(
        f"  a posteriori over the {ob['scenario']} run ({ob['steps']} periods, {ob['plant']} "
        f"plant): worst gap {ob['gap']:.3g}, first move within {ob['first_move_code']:.3g} "
        f"code, predicted rates within {ob['rate_dps']:.3g} deg/s; {ob['overflows']} overflows"
    )
