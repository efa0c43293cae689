"""The configured plant, prediction model, GPC design and limits.

>>> from gpcemu.core.config import resolve
>>> cfg = resolve(preset="proposed")
>>> num, den = prediction_model(cfg)
>>> [round(c, 4) for c in den]
[1.0, -1.8731, 0.7236]
>>> limits(cfg)
(12000.0, 12000.0)
"""

from __future__ import annotations

import dataclasses
from functools import lru_cache

import numpy as np

from gpcemu.core.design.gpc import GpcDesign, design_gpc, discretize, scale_denominator
from gpcemu.core.design.pack import reference_of
from gpcemu.core.design.spec import FirmwareSpec, QpSpec
from gpcemu.core.schema import Config, eps_weights, q_weights


def plant_tf(cfg: Config) -> tuple[float, float, float]:
    """The true plant's ``(gain, a2, a1)`` with the load-inertia factor applied.

    ``T_m = R_a J_L / (K_E K_T)`` scales with the inertia, ``T_e`` does not, so both
    ``a1 = T_m`` and ``a2 = T_m T_e`` scale by the factor.
    """
    f = cfg.plant.inertia_factor
    return cfg.plant.gain_dps_per_code, cfg.plant.tm_te_s2 * f, cfg.plant.tm_s * f


def discrete_plant(cfg: Config) -> tuple[list[float], list[float]]:
    """The nominal plant (inertia factor 1) discretised as configured: eq. (24)."""
    num, den = _discretized(
        cfg.plant.gain_dps_per_code,
        cfg.plant.tm_te_s2,
        cfg.plant.tm_s,
        cfg.sim.ts_s,
        cfg.model.discretization,
    )
    return list(num), list(den)


@lru_cache(maxsize=64)
def _discretized(gain: float, a2: float, a1: float, ts_s: float, method: str):
    num, den = discretize(gain, a2, a1, ts_s, method)
    return tuple(num), tuple(den)  # shared: immutable


def prediction_model(cfg: Config) -> tuple[list[float], list[float]]:
    """The controller's model ``(num, den)``: eq. (25), or as given in the config."""
    if cfg.model.num:
        return list(cfg.model.num), list(cfg.model.den)
    num, den = discrete_plant(cfg)
    return num, scale_denominator(den, cfg.model.denominator_factor)


def design(cfg: Config) -> GpcDesign:
    """The GPC designed on the prediction model; computed once per distinct design (a run
    asks for it for the float64 parameters and for the quantisation; a campaign that
    changes only the plant asks again for the same design). The design's arrays are
    read-only, so the shared object cannot be changed by a caller."""
    key = (_values(cfg.plant), _values(cfg.model), _values(cfg.controller), cfg.sim.ts_s)
    d = _DESIGNS.get(key)
    if d is None:
        if len(_DESIGNS) >= DESIGN_CACHE_SIZE:
            _DESIGNS.pop(next(iter(_DESIGNS)))  # the oldest
        d = _DESIGNS[key] = _design(cfg)
    return d


DESIGN_CACHE_SIZE = 128
_DESIGNS: dict[tuple, GpcDesign] = {}


def _values(section) -> tuple:
    """A configuration section's values, in field order, hashable (lists as tuples)."""
    return tuple(tuple(v) if isinstance(v, list) else v for v in vars(section).values())


def _design(cfg: Config) -> GpcDesign:
    num, den = prediction_model(cfg)
    c = cfg.controller
    d = design_gpc(den, num, c.p, c.lam, c.alpha, q_weights(c), eps_weights(c), c.correction)
    for f in dataclasses.fields(d):
        v = getattr(d, f.name)
        if isinstance(v, np.ndarray):
            v.setflags(write=False)
    return d


def limits(cfg: Config) -> tuple[float, float]:
    """``(u_max_code, du_max_code)``: the voltage bounds of Table 2 in code units."""
    c = cfg.controller
    return c.u_max_v / c.volts_per_code, c.du_max_v / c.volts_per_code


def firmware_spec(cfg: Config) -> FirmwareSpec:
    """The firmware's limits and word sizing of ``cfg``."""
    c, fw = cfg.controller, cfg.firmware
    u_max, du_max = limits(cfg)
    return FirmwareSpec(
        u_max,
        du_max,
        c.error_limit_dps,
        fw.rate_fullscale_dps,
        c.error_reference,
        fw.range_margin,
        fw.rel_tol,
    )


def qp_spec(cfg: Config) -> QpSpec:
    """The constrained step's problem of ``cfg`` besides the design."""
    c = cfg.controller
    return QpSpec(
        c.qp_range_dps, c.envelope == "step", c.envelope_pct, c.rate_limit_dps, c.envelope_penalty
    )


def reference_params(cfg: Config) -> np.ndarray:
    """The float64 reference's parameter array for ``cfg``."""
    return reference_of(design(cfg), firmware_spec(cfg))
