"""A configuration derived once: the plan a run, a bundle or a campaign row is built from.

A :class:`~gpcemu.core.schema.Config` is data: :func:`gpcemu.core.config.resolve` parses it
and checks each key against its own range, nothing more. :func:`plan` derives the rest, in
order, each stage refusing with a :class:`ConfigError` that names its keys:

1. the rules between keys and the quantities derived from them
   (:func:`gpcemu.core.derived.check`: the run's length, the PWM block's integers, the
   plant's modes against the clock tick, the GPC design's conditioning, the codes' bounds);
2. the GPC design (:func:`gpcemu.core.model.design`);
3. the controller's arithmetic: the Q-format words (``sim.controller = "fixed"``), and for
   the constrained step its iteration count and its problem (quantised, or in floating point);
4. the emulated hardware (PWM map, motor, gyro, latency);
5. the controller's parameter arrays in its number type.

The plan is frozen and kept: :func:`plan` of the same configuration (by value) returns the
same plan, the one memo of these stages (at most :data:`PLANS_MAX` plans, the oldest
dropped). Its parts are shared between the runs built from it: read them, never write them;
:meth:`Plan.controller` hands each run fresh states and its own copy of the parameters.

>>> from gpcemu.core.config import resolve
>>> p = plan(resolve(flags={"sim.controller": "fixed"}))
>>> p.hardware.pwm.tbprd, p.controller().rate_frac, p.qp_iterations
(2500, 17, 0)
>>> plan(resolve(flags={"sim.controller": "fixed"})) is p
True
>>> plan(resolve(overrides=["gyro.lsb_dps=1e-300"]))  # doctest: +ELLIPSIS
Traceback (most recent call last):
...
gpcemu.output.errors.ConfigError: config key 'gyro.lsb_dps' = 1e-300 (allowed: 0 or ...)
"""

from __future__ import annotations

import copy
from dataclasses import dataclass

import numpy as np

from gpcemu.core import build, derived
from gpcemu.core.config import validate, with_values
from gpcemu.core.design.gpc import GpcDesign
from gpcemu.core.design.pack import params_f32, reference_of
from gpcemu.core.design.qp import QpDesign, certificate, design_qp, pack_qp
from gpcemu.core.design.quantize import Quantized, quantize
from gpcemu.core.design.quantize_qp import QuantizedQp, quantize_qp
from gpcemu.core.design.spec import FirmwareSpec, QpSpec
from gpcemu.core.model import design, firmware_spec, qp_spec
from gpcemu.core.qp_count import iterations
from gpcemu.core.schema import Config
from gpcemu.output.errors import InvariantError
from gpcemu_emulator.controller import Controller
from gpcemu_emulator.hardware import Hardware
from gpcemu_firmware import layout as L
from gpcemu_firmware import qp_layout as Q

PLANS_MAX = 64
"""Plans kept (a run asks for its plan at every stage it passes; a campaign's rows are
each a plan of their own, so the memo is bounded)."""


@dataclass(frozen=True)
class Plan:
    """Everything a run, a bundle or a row is built from, derived once from ``cfg``."""

    cfg: Config  # the configuration, a private copy (read it, never change it)
    design: GpcDesign  # the GPC designed on the prediction model
    firmware: FirmwareSpec  # the firmware's limits and word sizing
    qp: QpSpec | None  # the constrained step's problem besides the design; None: clamp
    hardware: Hardware  # the emulated PWM block, motor, gyro and write latency
    quantized: Quantized | None  # the Q-format words (sim.controller = "fixed"), else None
    qp_iterations: int  # the constrained step's iteration count N; 0 for the clamp step
    quantized_qp: QuantizedQp | None  # the constrained problem in Q format (fixed, qp)
    qp_design: QpDesign | None  # the constrained problem in float64 (floating point, qp)
    qp_certificate: dict | None  # the constrained solver's a priori one; None: clamp step
    params: Controller  # the controller's parameter arrays (its states unused: zeros)

    def q_format(self) -> tuple[Quantized, QuantizedQp | None]:
        """The Q-format words, and the constrained step's (None for the clamp step), of a
        plan of the Q-format firmware (:func:`plan_fixed`)."""
        if self.quantized is None:
            raise InvariantError("the Q-format words of a plan in floating point")
        return self.quantized, self.quantized_qp

    def controller(self) -> Controller:
        """The controller in fresh states, with its own copy of the parameters."""
        c = self.params
        fresh = lambda a: None if a is None else np.zeros_like(a)
        own = lambda a: None if a is None else a.copy()
        return Controller(fresh(c.st), own(c.prm), fresh(c.qs), own(c.qp), c.rate_frac)


def rules(cfg: Config) -> Config:
    """``cfg``, after the plan's first stage alone: every key in its range and every rule
    between keys (what a command checks of its configuration before it writes anything,
    and a campaign of each point before anything runs)."""
    validate(cfg)
    _checked(cfg, _key(cfg))
    return cfg


def _checked(cfg: Config, key: tuple) -> None:
    """The rules between keys (:func:`gpcemu.core.derived.check`), once per configuration:
    a command checks them at its door and plans the same configuration after, and a
    verdict is a function of the values alone. Only passes are kept (a refusal raises)."""
    if key in _PASSED:
        return
    derived.check(cfg)
    if len(_PASSED) >= PLANS_MAX:
        _PASSED.pop(next(iter(_PASSED)))  # the oldest
    _PASSED[key] = None


def plan(cfg: Config) -> Plan:
    """The plan of ``cfg`` (see the module): kept, so asking again costs a lookup."""
    validate(cfg)
    key = _key(cfg)
    p = _PLANS.get(key)
    if p is None:
        _checked(cfg, key)
        p = _derive(copy.deepcopy(cfg))
        if len(_PLANS) >= PLANS_MAX:
            _PLANS.pop(next(iter(_PLANS)))  # the oldest
        _PLANS[key] = p
    return p


_PLANS: dict[tuple, Plan] = {}
_PASSED: dict[tuple, None] = {}  # the keys whose rules passed (an ordered set, bounded)


def plan_fixed(cfg: Config) -> Plan:
    """The plan of ``cfg`` on the Q-format firmware (``sim.controller = "fixed"``): what
    the Q-format C, the quantisation's report and the bench's Q-format rows are built from,
    whichever arithmetic ``cfg`` runs."""
    return plan(cfg if cfg.sim.controller == "fixed" else with_values(cfg, FIXED))


FIXED = {"sim.controller": "fixed"}


def _key(cfg: Config) -> tuple:
    """The configuration's values, section by section, hashable and exact: equal keys are
    equal values of equal types (``-0.0`` is not ``0.0``, ``1.0`` not ``1``)."""
    return tuple(tuple(map(_exact, vars(getattr(cfg, s)).values())) for s in vars(cfg))


def _exact(v) -> tuple:
    if isinstance(v, list):
        return ("list", *map(_exact, v))
    if isinstance(v, float):
        return ("float", v.hex())
    return (type(v).__name__, v)


def _derive(cfg: Config) -> Plan:
    d, fw = design(cfg), firmware_spec(cfg)
    qs = qp_spec(cfg) if cfg.controller.constraints == "qp" else None
    qz = qq = qd = None
    n_iter = 0
    if cfg.sim.controller == "fixed":
        qz = quantize(d, fw)
        if qs is not None:
            n_iter = iterations(cfg, qz)
            qq = quantize_qp(d, fw, qs, qz, n_iter)
    elif qs is not None:
        n_iter = iterations(cfg)
        qd = design_qp(d, fw, qs, n_iter)
    cert = qq.certificate if qq is not None else None if qd is None else certificate(qd)
    hw = build.hardware(cfg)
    prm = _params(cfg, d, fw, qz, qq, qd)
    return Plan(cfg, d, fw, qs, hw, qz, n_iter, qq, qd, cert, prm)


def _params(
    cfg: Config,
    d: GpcDesign,
    fw: FirmwareSpec,
    qz: Quantized | None,
    qq: QuantizedQp | None,
    qd: QpDesign | None,
) -> Controller:
    """The controller's arrays in its arithmetic: the firmware's quantised words
    (``"fixed"``), the reference's parameters rounded to single (``"float32"``) or the
    float64 reference's; the constrained problem's arrays, or None for the clamp step."""
    if qz is not None:
        st = np.zeros(L.ST_SIZE, np.int32)
        if qq is None:
            return Controller(st, qz.prm, None, None, qz.qy)
        return Controller(st, qz.prm, np.zeros(Q.QS_SIZE, np.int32), qq.prm, qz.qy)
    fprm = reference_of(d, fw)
    single = cfg.sim.controller == "float32"
    word = np.float32 if single else np.float64
    prm = params_f32(fprm) if single else fprm
    st = np.zeros(L.ST_SIZE, word)
    if qd is None:
        return Controller(st, prm, None, None, 0)
    fqp = pack_qp(qd)
    return Controller(st, prm, np.zeros(Q.QS_SIZE, word), params_f32(fqp) if single else fqp, 0)
