"""A configuration's design parts, as the tests ask for them one at a time: each is the
typed design function on the parts the plan reads from the configuration
(``gpcemu.core.model``), so a test of one stage does not build the others."""

from __future__ import annotations

from gpcemu.core.design.qp import QpDesign, design_qp
from gpcemu.core.design.qp_check import IdealRun
from gpcemu.core.design.quantize import Quantized, quantize
from gpcemu.core.design.quantize_qp import QuantizedQp, quantize_qp
from gpcemu.core.model import design, firmware_spec, plant_tf, qp_spec
from gpcemu.core.qp_count import iterations
from gpcemu.core.scenario import scenario_signals
from gpcemu.core.schema import Config
from gpcemu_emulator.ideal_plant import zoh_matrices


def q_words(cfg: Config) -> Quantized:
    """The Q-format words of ``cfg``'s design."""
    return quantize(design(cfg), firmware_spec(cfg))


def qp_words(cfg: Config, qz: Quantized | None = None) -> QuantizedQp:
    """The constrained step's Q-format words of ``cfg``, with its iteration count."""
    qz = q_words(cfg) if qz is None else qz
    return quantize_qp(design(cfg), firmware_spec(cfg), qp_spec(cfg), qz, iterations(cfg, qz))


def qp_problem(cfg: Config, n_iter: int) -> QpDesign:
    """The constrained problem of ``cfg``'s design in float64, solved in ``n_iter``."""
    return design_qp(design(cfg), firmware_spec(cfg), qp_spec(cfg), n_iter)


def ideal_run(cfg: Config) -> IdealRun:
    """``cfg``'s closed loop on its ideal plant (its scenario's set-points and base)."""
    ad, bd = zoh_matrices(*plant_tf(cfg), cfg.sim.ts_s)
    _, sp, base = scenario_signals(cfg)
    return IdealRun(ad, bd, sp, base)
