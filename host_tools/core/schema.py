"""The configuration's schema: every key with its default, its type and its range.

A configuration is a :class:`Config` of eleven sections. Each key states once, beside its
default, its type (a ``Literal`` for a choice) and its range (:func:`key`), and a comment
says where the range comes from. Every range is finite: it is what a real photoelectric
tracking servo, its DSP and its FPGA can have, widened so that a user's own rig fits.
The rules that tie keys together, and the quantities the emulator derives from several
keys, are checked in :mod:`gpcemu.core.derived`; :mod:`gpcemu.core.config` reads presets,
files and ``--set`` overrides into a :class:`Config` and runs both. What a key allows,
and the refusal of a value, is :class:`gpcemu.core.key_spec.KeySpec`.

>>> SPECS["controller.alpha"].describe()
'0 < alpha < 1'
>>> SPECS["model.den"].describe()
'a list of 0 to 4 numbers, each from -1000 to 1000'
"""

from __future__ import annotations

import dataclasses
import typing
from dataclasses import dataclass, field
from typing import Any, Literal

from gpcemu.core.design.names import (
    ORDER_MAX,
    P_MAX,
    Correction,
    Discretization,
    ErrorReference,
    weight_list,
)
from gpcemu.core.key_spec import KeySpec
from gpcemu_emulator.names import ControllerName, LoadMode, Modulation, ScenarioName

Constraints = Literal["clamp", "qp"]
"""The increment the controller applies: the unconstrained one clamped (the paper's soft
constraints) or the first move of the constrained problem (``gpcemu_firmware.qp_layout``)."""
Envelope = Literal["none", "step"]
"""The constrained problem's soft output envelope: none, or the set-point plus
``controller.envelope_pct`` % of the step on the overshoot side of each step."""
PlantName = Literal["emulated", "ideal"]
"""The emulated hardware (PWM, motor, gyro) or the continuous plant advanced exactly."""
MotorSource = Literal["derived", "given"]
LatencySource = Literal["given", "cost_model"]

CONFIG_FILE_MAX_BYTES = 1 << 20
INT_DIGITS_MAX = 30
"""The longest integer literal read (every integer key fits in 10 digits)."""
NESTING_MAX = 4
"""The deepest nesting of arrays and tables read (the schema needs 1)."""
TICK_TABLE_MAX_MIB = 512
"""The emulated loop keeps a 4x4 and a 4x3 float64 table per tick of a carrier period."""
MONTH_S = 30 * 86400.0
"""The longest run (and so the latest time of any window in it): 30 days."""
SEED_MAX = 2**32 - 1
"""Seeds are those of numpy's generators: 0 to 2^32 - 1."""


def key(
    default: Any,
    *,
    ge: float | None = None,
    gt: float | None = None,
    le: float | None = None,
    lt: float | None = None,
    length: tuple[int, int] = (0, 0),
    allowed: str = "",
) -> Any:
    """A configuration key: its default and its range (``ge``/``gt``, ``le``/``lt``, for a
    list the range of each element and ``length = (min, max)``); ``allowed`` replaces the
    generated description of the range in messages."""
    meta = {"ge": ge, "gt": gt, "le": le, "lt": lt, "length": length, "allowed": allowed}
    if isinstance(default, list):
        return field(default_factory=lambda: list(default), metadata=meta)
    return field(default=default, metadata=meta)


@dataclass
class PlantConfig:
    """The true plant, eq. (23): ``G(s) = gain / (tm_te_s2 s^2 + tm_s s + 1)``."""

    # deg/s per code in steady state: 1e-6 (a 60 V bus gives 0.2 deg/s) to 100 (a code
    # of one LSB spins the platform at 100 deg/s); the paper's is 0.05358
    gain_dps_per_code: float = key(0.05358, ge=1e-6, le=100.0)
    # T_m T_e: the electrical time constant (1 us .. 1 s) times the mechanical one
    tm_te_s2: float = key(0.001667, ge=1e-10, le=100.0)  # s^2
    tm_s: float = key(0.7588, ge=1e-4, le=1000.0)  # T_m, s: a bare rotor to a telescope
    # load inertia J_L / J_L,nominal (scales T_m): the paper sweeps 0.5 to 4
    inertia_factor: float = key(1.0, ge=0.01, le=100.0)


@dataclass
class ModelConfig:
    """The prediction model, eq. (25): the discrete plant's denominator times a factor,
    or ``num``/``den`` (powers of z^-1) given directly."""

    discretization: Discretization = key("bilinear")
    denominator_factor: float = key(1.15, ge=0.01, le=100.0)  # the paper's is 1.15
    # coefficients of a discrete model of order <= ORDER_MAX: a polynomial whose roots
    # are inside a circle of radius 10 has coefficients below C(3, k) 10^k = 1000
    num: list[float] = key([], ge=-1000.0, le=1000.0, length=(0, ORDER_MAX + 1))
    den: list[float] = key([], ge=-1000.0, le=1000.0, length=(0, ORDER_MAX + 1))


@dataclass
class ControllerConfig:
    """GPC parameters, Table 2. Weights ``q_j = 1 + q_slope (j - q_index_origin)`` and
    ``eps_j = 1 + eps_slope (j - eps_index_origin)`` for rows j = 1..p, unless the
    vectors ``q`` / ``eps`` are given (length p)."""

    p: int = key(6, ge=1, le=P_MAX)
    alpha: float = key(0.73, gt=0, lt=1)
    # lambda weighs (code)^2 against (deg/s)^2: 0 to 1e6 (Table 2's 2e-6; at 1e6 a code
    # step costs as much as a 1000 deg/s error)
    lam: float = key(2e-6, ge=0, le=1e6)
    # weight slopes: |slope| (p - 1) of 1000 over the longest horizon is a weight ratio
    # no design needs; each resulting q_j and eps_j is then checked (gpcemu.core.derived)
    q_slope: float = key(0.1, ge=-100.0, le=100.0)
    q_index_origin: int = key(0, ge=-P_MAX, le=P_MAX)
    q: list[float] = key([], gt=0, le=1e6, length=(0, P_MAX))  # Q positive definite
    eps_slope: float = key(3.4, ge=-100.0, le=100.0)
    eps_index_origin: int = key(1, ge=-P_MAX, le=P_MAX)
    # correction weights: 0 (none) to 1e3; the paper's largest is 1 + 3.4 * 5 = 18
    eps: list[float] = key([], ge=0, le=1e3, length=(0, P_MAX))
    correction: Correction = key("integral")
    error_reference: ErrorReference = key("corrected")  # docs/paper-notes.md, reading 3
    # voltage bounds |A_U U| <= B_U, |A_dU dU| <= B_U: 1 mV to a 1 kV bus; their code
    # equivalents must fit the firmware's 16-bit code (gpcemu.core.derived)
    u_max_v: float = key(45.0, ge=1e-3, le=1000.0)
    du_max_v: float = key(45.0, ge=1e-3, le=1000.0)
    # A_U = A_dU = 0.00375 I: volts per code, 1 uV to 1 V
    volts_per_code: float = key(0.00375, ge=1e-6, le=1.0)
    # |e(t)|, |E(t)| clamped here (anti-windup), up to the largest gyro full scale
    error_limit_dps: float = key(100.0, ge=1e-6, le=1e5)
    constraints: Constraints = key("clamp")
    # The keys from here to qp_range_dps are the constrained step's: envelope and
    # rate_limit_dps are refused under the clamp (gpcemu.core.derived), the others are
    # ignored there (tested: a clamp run is the same whatever they hold)
    envelope: Envelope = key("none")
    envelope_pct: float = key(1.0, ge=0.0, le=100.0)  # 0 (no overshoot) to a whole step
    # an absolute bound on every predicted rate, soft; 0 = none (up to the gyro full
    # scale, gpcemu.core.derived)
    rate_limit_dps: float = key(0.0, ge=0.0, le=1e5)
    # the exact penalty: objective cost per deg/s of violation per row, 1e-3 to 1e9
    # (the objective weighs (deg/s)^2; a penalty above every multiplier is exact)
    envelope_penalty: float = key(1000.0, ge=1e-3, le=1e9)
    # iterations of the solver: its time is a constant (up to gpcemu_firmware.qp_layout.N_MAX);
    # 0 = the quantiser chooses the fewest that certify qp_rate_tol_dps
    qp_iterations: int = key(0, ge=0, le=64)
    # the certificate N must reach: every predicted rate within this of the optimal
    # plan's, every period of the scenario on the nominal plant, deg/s (up to the gyro
    # full scale, gpcemu.core.derived)
    qp_rate_tol_dps: float = key(0.1, gt=0.0, le=1e5)
    # the operating range of the constrained step's range analysis and certificate:
    # |row errors|, |set-point - rate| and |step| up to this, deg/s
    qp_range_dps: float = key(100.0, ge=1e-3, le=1e5)


@dataclass
class ScenarioConfig:
    """What the loop is asked to do."""

    name: ScenarioName = key("step")
    # set-points up to the largest gyro full scale (firmware.rate_fullscale_dps bounds
    # the one in use, gpcemu.core.derived)
    step_dps: float = key(5.0, ge=-1e5, le=1e5)
    square_amplitude_dps: float = key(5.0, ge=-1e5, le=1e5)
    square_period_s: float = key(4.0, gt=0, le=MONTH_S)
    square_duty: float = key(0.5, gt=0, lt=1)
    # base rocking: up to a full turn of amplitude, up to 1 kHz (and below the control
    # rate's Nyquist frequency, gpcemu.core.derived)
    rocking_amplitude_deg: float = key(2.0, ge=-360.0, le=360.0)
    rocking_freq_hz: float = key(1.0, gt=0, le=1000.0)
    transient_s: float = key(1.0, ge=0, le=MONTH_S)  # rocking metrics start after this
    duration_s: float = key(
        0.0,
        ge=0,
        le=MONTH_S,
        allowed="0 (the scenario's default) "
        "or a duration of at least 10 samples and at most 30 days (2592000 s)",
    )


@dataclass
class PwmConfig:
    """The FPGA PWM block and H-bridge (gpcemu_emulator.pwm)."""

    clock_hz: float = key(100e6, ge=1e6, le=1e9)  # FPGA fabric clocks: 1 MHz to 1 GHz
    carrier_hz: float = key(20e3, ge=1.0, le=10e6)  # at least one carrier per second
    bus_v: float = key(60.0, ge=1e-3, le=1000.0)  # up to a 1 kV bus
    modulation: Modulation = key("bipolar")
    load: LoadMode = key("zero")  # when the shadow compare loads
    dead_band_ticks: int = key(0, ge=0, le=2**24)  # below half a carrier (derived)


@dataclass
class MotorConfig:
    """The DC torque motor (gpcemu_emulator.motor). With parameters = "derived", l_h, k_e, k_t
    and j_kgm2 stay 0 and are derived from [plant] and r_ohm so that eq. (23) holds;
    with "given", all four must be given."""

    parameters: MotorSource = key("derived")
    r_ohm: float = key(8.0, ge=1e-4, le=1e4)  # armature: 0.1 mOhm to 10 kOhm
    l_h: float = key(0.0, ge=0, le=100.0)  # armature inductance, up to 100 H
    k_e: float = key(0.0, ge=0, le=1e4)  # V s/rad (torque motors: 0.01 to 100)
    k_t: float = key(0.0, ge=0, le=1e4)  # N m/A
    j_kgm2: float = key(0.0, ge=0, le=1e6)  # a bare rotor to a large telescope
    viscous_nms: float = key(0.0, ge=0, le=1e6)  # N m s/rad
    coulomb_nm: float = key(0.0, ge=0, le=1e6)  # N m
    disturbance_nm: float = key(0.0, ge=-1e6, le=1e6)  # N m
    friction_substep_ticks: int = key(100, ge=1, le=2**24)  # within a period (derived)


@dataclass
class GyroConfig:
    """The rate gyro (gpcemu_emulator.gyro). Noise off by default (reproduction runs);
    configs/hardware.toml sets a fibre-optic-gyro level."""

    bandwidth_hz: float = key(2000.0, ge=0, le=1e6)  # 0: ideal (no dynamics)
    damping: float = key(0.707, ge=0.01, le=100.0)
    # angle random walk, deg/sqrt(h): navigation FOGs 1e-4, MEMS rate sensors about 1
    arw_deg_rth: float = key(0.0, ge=0, le=100.0)
    bias_dps: float = key(0.0, ge=-1e5, le=1e5)
    # 0: no quantisation beyond the firmware's; else at most 2^31 LSBs per full scale
    # (gpcemu.core.derived)
    lsb_dps: float = key(0.0, ge=0, le=1e3)
    sample_offset_us: float = key(0.0, ge=0, le=1e6)  # from the ISR start (derived)
    seed: int = key(1, ge=0, le=SEED_MAX)


@dataclass
class DspConfig:
    """The DSP's timing. latency_source = "cost_model" takes the time from the ISR's
    start to the code's write from the cycle budget of the generated C
    (gpcemu.core.design.op_counts) instead of latency_us."""

    latency_us: float = key(20.0, ge=0, le=1e6)  # gyro read to code written (derived)
    latency_source: LatencySource = key("given")


@dataclass
class SimConfig:
    """How the loop runs."""

    ts_s: float = key(0.001, ge=1e-5, le=1.0)  # control period: 100 kHz to 1 Hz
    controller: ControllerName = key("float")
    plant: PlantName = key("emulated")
    carrier_trace_start_s: float = key(0.02, ge=0, le=MONTH_S)
    carrier_trace_periods: int = key(6, ge=0, le=1000)  # carrier-rate trace window


@dataclass
class FirmwareConfig:
    """Fixed-point quantisation (see gpcemu.core.design.quantize)."""

    # gyro full scale (the rate saturates here): 1 deg/s to a 100,000 deg/s rotor
    rate_fullscale_dps: float = key(1000.0, ge=1.0, le=1e5)
    range_margin: float = key(2.0, ge=1, le=1000.0)  # signal ranges widened by this
    rel_tol: float = key(1e-6, ge=1e-12, le=0.1)  # largest error of a constant


GyroFault = Literal["none", "dropout", "stuck", "spikes", "bias_step", "saturation"]
"""dropout: the gyro's output holds its last sample; stuck: it reads gyro_value_dps;
spikes: gyro_value_dps added every gyro_spike_every samples; bias_step: gyro_value_dps
added to every sample; saturation: it reads its full scale (firmware.rate_fullscale_dps)
with the sign of gyro_value_dps (+ for 0)."""


@dataclass
class FaultsConfig:
    """Faults injected into the emulated hardware, each over a time window [start, end) of
    the run (an empty window: off): a gyro fault, an ISR overrun (the ISR's compute runs
    past the period, so its write to the FPGA is missed), a sag of the bus voltage."""

    gyro: GyroFault = key("none")
    gyro_start_s: float = key(0.0, ge=0, le=MONTH_S)
    gyro_end_s: float = key(0.0, ge=0, le=MONTH_S)
    gyro_value_dps: float = key(0.0, ge=-1e5, le=1e5)  # up to the largest full scale
    gyro_spike_every: int = key(50, ge=1, le=2**31 - 1)
    overrun_start_s: float = key(0.0, ge=0, le=MONTH_S)
    overrun_end_s: float = key(0.0, ge=0, le=MONTH_S)
    bus_sag_start_s: float = key(0.0, ge=0, le=MONTH_S)
    bus_sag_end_s: float = key(0.0, ge=0, le=MONTH_S)
    bus_sag_v: float = key(0.0, ge=0, le=1000.0)  # the bus during the sag


@dataclass
class Config:
    """The whole configuration."""

    plant: PlantConfig = field(default_factory=PlantConfig)
    model: ModelConfig = field(default_factory=ModelConfig)
    controller: ControllerConfig = field(default_factory=ControllerConfig)
    scenario: ScenarioConfig = field(default_factory=ScenarioConfig)
    pwm: PwmConfig = field(default_factory=PwmConfig)
    motor: MotorConfig = field(default_factory=MotorConfig)
    gyro: GyroConfig = field(default_factory=GyroConfig)
    dsp: DspConfig = field(default_factory=DspConfig)
    sim: SimConfig = field(default_factory=SimConfig)
    firmware: FirmwareConfig = field(default_factory=FirmwareConfig)
    faults: FaultsConfig = field(default_factory=FaultsConfig)

    def to_dict(self) -> dict:
        """Plain nested dict (JSON-ready)."""
        return dataclasses.asdict(self)


PRESETS: dict[str, dict[str, dict]] = {
    "conventional": {"controller": {"q_slope": 0.0, "correction": "none"}},
    "eps1.7": {"controller": {"q_slope": 0.0, "eps_slope": 1.7, "correction": "integral"}},
    "proposed": {
        "controller": {
            "q_slope": 0.1,
            "q_index_origin": 0,
            "eps_slope": 3.4,
            "eps_index_origin": 1,
            "correction": "integral",
        }
    },
}
"""Named controllers of the paper (Sec. IV.A.1); all keep Table 2's alpha, p, lambda."""

DEFAULT_DURATION_S = {"step": 0.3, "square": 8.0, "rocking": 6.0}
PLANTS: tuple[str, ...] = typing.get_args(PlantName)


def _specs() -> dict[str, KeySpec]:
    out = {}
    for sec in dataclasses.fields(Config):
        cls = type(getattr(Config(), sec.name))
        hints = typing.get_type_hints(cls)
        for f in dataclasses.fields(cls):
            hint = hints[f.name]
            name = f"{sec.name}.{f.name}"
            m = f.metadata
            if typing.get_origin(hint) is Literal:
                out[name] = KeySpec(name, str, typing.get_args(hint), allowed=m["allowed"])
            else:
                kind = typing.get_origin(hint) or hint
                out[name] = KeySpec(
                    name, kind, (), m["ge"], m["gt"], m["le"], m["lt"], m["length"], m["allowed"]
                )
    return out


SPECS: dict[str, KeySpec] = _specs()
"""Every key of the configuration, by ``section.name``."""


def q_weights(c: ControllerConfig):
    """The error weights q_1..q_p of a controller configuration."""
    return c.q if c.q else weight_list(c.p, c.q_slope, c.q_index_origin)


def eps_weights(c: ControllerConfig):
    """The correction weights eps_1..eps_p of a controller configuration."""
    return c.eps if c.eps else weight_list(c.p, c.eps_slope, c.eps_index_origin)


def duration_s(cfg: Config) -> float:
    """The run's length: the configured one, or the scenario's default."""
    return cfg.scenario.duration_s or DEFAULT_DURATION_S[cfg.scenario.name]


def dump_toml(cfg: Config, header: str = "") -> str:
    """``cfg`` as TOML text that :func:`resolve` reads back to the same configuration."""

    def lit(v):
        if isinstance(v, str):
            return f'"{v}"'
        if isinstance(v, list):
            return "[" + ", ".join(repr(float(x)) for x in v) + "]"
        return repr(v)

    lines = [f"# {h}" for h in header.splitlines()] + ['preset = "proposed"']
    for sec in dataclasses.fields(cfg):
        lines += ["", f"[{sec.name}]"]
        for f in dataclasses.fields(getattr(cfg, sec.name)):
            lines.append(f"{f.name} = {lit(getattr(getattr(cfg, sec.name), f.name))}")
    return "\n".join(lines) + "\n"
