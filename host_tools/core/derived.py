"""What the emulator computes from several keys, derived and checked in one place.

:func:`check` runs after every key is inside its own range (:mod:`gpcemu.core.schema`) and
before anything runs: the first stage of a configuration's plan (:mod:`gpcemu.core.plan`).
It derives what the loops will be built from (the run's length in periods, the PWM
block's integers, the motor and gyro as one linear system and its poles against the clock
tick, the friction sub-step against the carrier, the GPC design and its conditioning, the
code bounds in 16 bits, the latency actually used) and refuses, in one line naming the
keys involved, any configuration whose derived quantities the emulator cannot represent
exactly or the firmware cannot hold. An internal assertion or
arithmetic exception that a configuration can reach is a rule missing here.

>>> from gpcemu.core.config import resolve
>>> check(resolve(overrides=["gyro.lsb_dps=1e-300"]))  # doctest: +ELLIPSIS
Traceback (most recent call last):
...
gpcemu.output.errors.ConfigError: config key 'gyro.lsb_dps' = 1e-300 (allowed: 0 or ...)
"""

from __future__ import annotations

import math

import numpy as np

from gpcemu.core.design.names import ORDER_MAX
from gpcemu.core.hardware_rules import hardware_rules
from gpcemu.core.key_spec import bad
from gpcemu.core.model import design, prediction_model
from gpcemu.core.schema import Config, duration_s, eps_weights, q_weights
from gpcemu.output.errors import ConfigError
from gpcemu_emulator.pwm import CODE_MAX

COND_MAX = 1e12
"""The largest condition number of the GPC's normal matrix ``G'QG + lambda I``: beyond
it the gain row loses more than 4 of float64's 16 digits and no Q format holds it."""
SETPOINT_MIN = 1e-6
"""The smallest non-zero set-point, of the full scale: a millionth (about two LSBs of the
firmware's rate word at the default full scale); the step metrics divide by it."""
DESIGN_KEYS = (
    "plant.gain_dps_per_code, plant.tm_te_s2, plant.tm_s, model.*, controller.p, "
    "controller.lam, controller.q*, sim.ts_s"
)


def check(cfg: Config) -> None:
    """Raise :class:`ConfigError` on the first rule between keys, or derived quantity,
    that does not hold. An arithmetic exception inside a group of rules is that group's
    refusal, naming the keys it reads."""
    for rules, keys in (
        (_model, "model.*"),
        (_weights, "controller.q*, controller.eps*, controller.p"),
        (_law, "controller.constraints, controller.envelope, controller.rate_limit_dps"),
        (_run, "scenario.duration_s, sim.ts_s, sim.controller, controller.constraints"),
        (_scenario, "scenario.*, firmware.rate_fullscale_dps, sim.ts_s"),
        (_faults, "faults.*, scenario.duration_s"),
        (hardware_rules, "plant.*, pwm.*, motor.*, gyro.*, dsp.*, sim.ts_s"),
        (_design, DESIGN_KEYS),
    ):
        with np.errstate(all="raise"):
            try:
                rules(cfg)
            except (FloatingPointError, OverflowError, ZeroDivisionError, np.linalg.LinAlgError):
                raise ConfigError(
                    f"a quantity derived from this configuration is not finite ({keys})"
                ) from None


def _ok(ok: bool, name: str, value, allowed: str) -> None:
    if not ok:
        raise bad(name, value, allowed)


CONSTRAINED_ONLY = ("envelope", "rate_limit_dps")
"""Keys that ask the constrained step for a bound: refused under the clamp, which has no
such bound (the constrained step's tuning keys, ``envelope_pct``, ``envelope_penalty``
and ``qp_*``, change nothing under the clamp: the schema says so beside them)."""


def _law(cfg: Config) -> None:
    c = cfg.controller
    if c.constraints != "clamp":
        return
    for name in CONSTRAINED_ONLY:
        v, none = getattr(c, name), getattr(Config().controller, name)
        _ok(
            v == none,
            f"controller.{name}",
            v,
            f"{none!r} under controller.constraints = 'clamp', which has no such bound; "
            f"set controller.constraints = 'qp' for it",
        )


def _model(cfg: Config) -> None:
    m = cfg.model
    if m.num or m.den:
        _ok(
            1 <= len(m.den) - 1 <= ORDER_MAX and m.den[0] == 1.0,
            "model.den",
            m.den,
            f"[1, a1, ...] with 1 to {ORDER_MAX} coefficients after the leading 1",
        )
        _ok(
            1 <= len(m.num) <= ORDER_MAX + 1 and m.num[0] != 0.0,
            "model.num",
            m.num,
            f"[b0, b1, ...] with b0 != 0 and 1 to {ORDER_MAX + 1} terms",
        )


def _weights(cfg: Config) -> None:
    c = cfg.controller
    for name, vec in (("controller.q", c.q), ("controller.eps", c.eps)):
        _ok(not vec or len(vec) == c.p, name, vec, f"empty or a list of p = {c.p} numbers")
    q = [float(x) for x in q_weights(c)]
    _ok(
        all(0 < x <= 1e6 for x in q),
        "controller.q_slope" if not c.q else "controller.q",
        q,
        "every q_j from the slope and origin in 0 < q_j <= 1e6 (Q positive definite)",
    )
    eps = [float(x) for x in eps_weights(c)]
    _ok(
        all(0 <= x <= 1e3 for x in eps),
        "controller.eps_slope" if not c.eps else "controller.eps",
        eps,
        "every eps_j from the slope and origin in 0 <= eps_j <= 1000",
    )


def _run(cfg: Config) -> None:
    s, ts = cfg.scenario, cfg.sim.ts_s
    n = duration_s(cfg) / ts
    _ok(
        n >= 10,
        "scenario.duration_s" if s.duration_s else "sim.ts_s",
        s.duration_s if s.duration_s else ts,
        f"a run of at least 10 samples: duration {duration_s(cfg):g} s at sim.ts_s = {ts:g} s",
    )
    _ok(
        n < 2**31 - 1,
        "scenario.duration_s",
        s.duration_s,
        "fewer than 2^31 - 1 control periods (the firmware's int32 counters of saturations "
        "and overflows must not wrap)",
    )
    if cfg.sim.controller == "float32":
        _ok(
            n < 2**24,
            "scenario.duration_s",
            s.duration_s,
            "fewer than 2^24 control periods with sim.controller = float32 (its count of "
            "saturations is a single, exact up to 2^24)",
        )


def _scenario(cfg: Config) -> None:
    s, fs = cfg.scenario, cfg.firmware.rate_fullscale_dps
    for name in ("step_dps", "square_amplitude_dps"):
        v = getattr(s, name)
        _ok(  # beyond the full scale is allowed: the firmware's rate clamp is tested so
            v == 0 or SETPOINT_MIN * fs <= abs(v),
            f"scenario.{name}",
            v,
            f"0 (regulation) or a set-point above the gyro's resolution: |rate| >= "
            f"{SETPOINT_MIN:g} firmware.rate_fullscale_dps = {SETPOINT_MIN * fs:g} deg/s",
        )
    nyquist = 0.5 / cfg.sim.ts_s
    _ok(
        s.rocking_freq_hz < nyquist,
        "scenario.rocking_freq_hz",
        s.rocking_freq_hz,
        f"below the control rate's Nyquist frequency, {nyquist:g} Hz at sim.ts_s",
    )
    _ok(
        s.square_period_s >= 2 * cfg.sim.ts_s,
        "scenario.square_period_s",
        s.square_period_s,
        f"at least two control periods ({2 * cfg.sim.ts_s:g} s)",
    )


def _faults(cfg: Config) -> None:
    f = cfg.faults
    for name in ("gyro", "overrun", "bus_sag"):
        a, b = getattr(f, f"{name}_start_s"), getattr(f, f"{name}_end_s")
        _ok(b >= a, f"faults.{name}_end_s", b, f"a time >= faults.{name}_start_s = {a:g} s")
    if f.gyro != "none":
        _ok(
            f.gyro_end_s > f.gyro_start_s,
            "faults.gyro_end_s",
            f.gyro_end_s,
            "a time after faults.gyro_start_s (the gyro fault's window)",
        )
    if f.bus_sag_end_s > f.bus_sag_start_s:
        _ok(
            0 < f.bus_sag_v <= cfg.pwm.bus_v,
            "faults.bus_sag_v",
            f.bus_sag_v,
            f"the bus during the sag: 0 < V <= pwm.bus_v = {cfg.pwm.bus_v:g} V",
        )
    active = (
        f.gyro != "none"
        or f.overrun_end_s > f.overrun_start_s
        or (f.bus_sag_end_s > f.bus_sag_start_s)
    )
    _ok(
        not active or cfg.sim.plant == "emulated",
        "sim.plant",
        cfg.sim.plant,
        "emulated (faults are injected into the emulated hardware)",
    )


def _design(cfg: Config) -> None:
    c = cfg.controller
    num, den = prediction_model(cfg)
    _ok(
        all(math.isfinite(x) for x in (*num, *den)) and abs(num[0]) > 0,
        "model.num" if cfg.model.num else "plant.gain_dps_per_code",
        num,
        f"a finite prediction model with b0 != 0 ({DESIGN_KEYS})",
    )
    d = design(cfg)
    arrays = (d.g, d.G, d.F, d.H, d.k)
    mat = d.G.T @ np.diag(d.q) @ d.G + d.lam * np.eye(d.p)
    cond = float(np.linalg.cond(mat))
    finite = all(np.isfinite(x).all() for x in arrays) and math.isfinite(d.kc + d.c1)
    if not (finite and cond <= COND_MAX):
        raise ConfigError(
            f"the GPC design's normal matrix G'QG + lambda I has condition number "
            f"{cond:.3g} ({DESIGN_KEYS}; allowed: at most {COND_MAX:g})"
        )
    for name in ("u_max_v", "du_max_v"):
        v = getattr(c, name)
        codes = v / c.volts_per_code
        _ok(
            1 <= codes <= CODE_MAX,
            f"controller.{name}",
            v,
            f"a bound of 1 to {CODE_MAX} codes of controller.volts_per_code = "
            f"{c.volts_per_code:g} V (the firmware's 16-bit code): {codes:.6g} codes",
        )
    fs = cfg.firmware.rate_fullscale_dps
    _ok(
        c.rate_limit_dps <= fs,
        "controller.rate_limit_dps",
        c.rate_limit_dps,
        f"0 (none) or a bound within the gyro's full scale, firmware.rate_fullscale_dps "
        f"= {fs:g} deg/s",
    )
    _ok(
        c.qp_rate_tol_dps <= fs,
        "controller.qp_rate_tol_dps",
        c.qp_rate_tol_dps,
        f"a tolerance within the gyro's full scale, firmware.rate_fullscale_dps = {fs:g} deg/s",
    )
