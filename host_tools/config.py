"""Configuration: the paper's defaults, presets, TOML files and ``--set`` overrides.

A configuration is a :class:`Config` of ten sections. Resolution order: built-in defaults
(the paper's system), then a preset, then a TOML file, then ``--set section.key=value``
overrides. Each key states once, beside its default, its type (a ``Literal`` for a
choice) and its range (:func:`key`); :func:`validate` checks every key against that and
then the few rules that tie keys together. A bad value raises :class:`ConfigError` with
a one-line message that names the key and what is allowed.

Examples
--------
>>> cfg = resolve(preset="conventional", overrides=["controller.alpha=0.8"])
>>> cfg.controller.alpha, cfg.controller.correction
(0.8, 'none')
>>> resolve(overrides=["plant.gian=0.05"])  # doctest: +ELLIPSIS
Traceback (most recent call last):
...
host_tools.config.ConfigError: unknown config key 'plant.gian' in --set (allowed in ...)
>>> resolve(overrides=["pwm.modulation='tripolar'"])
Traceback (most recent call last):
...
host_tools.config.ConfigError: config key 'pwm.modulation' = 'tripolar' (allowed: bipolar, unipolar)
"""

from __future__ import annotations

import copy
import dataclasses
import math
import tomllib
import typing
from dataclasses import dataclass, field
from typing import Any, Literal

from emulator.controller import ControllerName
from emulator.pwm import LoadMode, Modulation, PwmSetupError, pwm_setup
from emulator.scenarios import ScenarioName
from host_tools.design.gpc import ORDER_MAX, P_MAX, Correction, Discretization, weights
from host_tools.design.pack import ErrorReference

PlantName = Literal["emulated", "ideal"]
"""The emulated hardware (PWM, motor, gyro) or the continuous plant advanced exactly."""
MotorSource = Literal["derived", "given"]
LatencySource = Literal["given", "cost_model"]

CONFIG_FILE_MAX_BYTES = 1 << 20
TICK_TABLE_MAX_MIB = 512
"""The emulated loop keeps a 4x4 and a 4x3 float64 table per tick of a carrier period."""


class ConfigError(ValueError):
    """A configuration value, key or file that is not allowed (one-line message)."""


def key(
    default: Any,
    *,
    ge: float | None = None,
    gt: float | None = None,
    le: float | None = None,
    lt: float | None = None,
    allowed: str = "",
) -> Any:
    """A configuration key: its default and its range (``ge``/``gt``, ``le``/``lt``);
    ``allowed`` replaces the generated description of the range in messages."""
    meta = {"ge": ge, "gt": gt, "le": le, "lt": lt, "allowed": allowed}
    if isinstance(default, list):
        return field(default_factory=lambda: list(default), metadata=meta)
    return field(default=default, metadata=meta)


@dataclass
class PlantConfig:
    """The true plant, eq. (23): ``G(s) = gain / (tm_te_s2 s^2 + tm_s s + 1)``."""

    gain_dps_per_code: float = key(0.05358, gt=0)
    tm_te_s2: float = key(0.001667, gt=0)  # T_m * T_e, s^2
    tm_s: float = key(0.7588, gt=0)  # T_m, s
    inertia_factor: float = key(1.0, gt=0)  # load inertia J_L / J_L,nominal (scales T_m)


@dataclass
class ModelConfig:
    """The prediction model, eq. (25): the discrete plant's denominator times a factor,
    or ``num``/``den`` (powers of z^-1) given directly."""

    discretization: Discretization = key("bilinear")
    denominator_factor: float = key(1.15, gt=0)
    num: list[float] = key([])
    den: list[float] = key([])


@dataclass
class ControllerConfig:
    """GPC parameters, Table 2. Weights ``q_j = 1 + q_slope (j - q_index_origin)`` and
    ``eps_j = 1 + eps_slope (j - eps_index_origin)`` for rows j = 1..p, unless the
    vectors ``q`` / ``eps`` are given (length p)."""

    p: int = key(6, ge=1, le=P_MAX)
    alpha: float = key(0.73, gt=0, lt=1)
    lam: float = key(2e-6, ge=0)
    q_slope: float = key(0.1)
    q_index_origin: int = key(0)
    q: list[float] = key([])
    eps_slope: float = key(3.4)
    eps_index_origin: int = key(1)
    eps: list[float] = key([])
    correction: Correction = key("integral")
    error_reference: ErrorReference = key("corrected")  # docs/paper-notes.md, reading 3
    u_max_v: float = key(45.0, gt=0)  # |A_U U| <= B_U
    du_max_v: float = key(45.0, gt=0)  # |A_dU dU| <= B_U
    volts_per_code: float = key(0.00375, gt=0)  # A_U = A_dU = 0.00375 I
    error_limit_dps: float = key(100.0, gt=0)  # |e(t)|, |E(t)| clamped here (anti-windup)


@dataclass
class ScenarioConfig:
    """What the loop is asked to do."""

    name: ScenarioName = key("step")
    step_dps: float = key(5.0)
    square_amplitude_dps: float = key(5.0)
    square_period_s: float = key(4.0, gt=0)
    square_duty: float = key(0.5, gt=0, lt=1)
    rocking_amplitude_deg: float = key(2.0)
    rocking_freq_hz: float = key(1.0, gt=0)
    transient_s: float = key(1.0, ge=0)  # rocking metrics start after this
    duration_s: float = key(
        0.0,
        ge=0,
        le=30 * 86400.0,
        allowed="0 (the scenario's default) "
        "or a duration of at least 10 samples and at most 30 days (2592000 s)",
    )


@dataclass
class PwmConfig:
    """The FPGA PWM block and H-bridge (emulator.pwm)."""

    clock_hz: float = key(100e6, gt=0)
    carrier_hz: float = key(20e3, gt=0)
    bus_v: float = key(60.0, gt=0)
    modulation: Modulation = key("bipolar")
    load: LoadMode = key("zero")  # when the shadow compare loads
    dead_band_ticks: int = key(0, ge=0)


@dataclass
class MotorConfig:
    """The DC torque motor (emulator.motor). With parameters = "derived", l_h, k_e, k_t
    and j_kgm2 stay 0 and are derived from [plant] and r_ohm so that eq. (23) holds;
    with "given", all four must be given."""

    parameters: MotorSource = key("derived")
    r_ohm: float = key(8.0, gt=0)
    l_h: float = key(0.0, ge=0)
    k_e: float = key(0.0, ge=0)  # V s/rad
    k_t: float = key(0.0, ge=0)  # N m/A
    j_kgm2: float = key(0.0, ge=0)
    viscous_nms: float = key(0.0, ge=0)
    coulomb_nm: float = key(0.0, ge=0)
    disturbance_nm: float = key(0.0)
    friction_substep_ticks: int = key(100, ge=1)


@dataclass
class GyroConfig:
    """The rate gyro (emulator.gyro). Noise off by default (reproduction runs);
    configs/hardware.toml sets a fibre-optic-gyro level."""

    bandwidth_hz: float = key(2000.0, ge=0)  # 0: ideal (no dynamics)
    damping: float = key(0.707, gt=0)
    arw_deg_rth: float = key(0.0, ge=0)  # angle random walk, deg/sqrt(h)
    bias_dps: float = key(0.0)
    lsb_dps: float = key(0.0, ge=0)  # 0: no quantisation beyond the firmware's
    sample_offset_us: float = key(0.0, ge=0)  # from the ISR start
    seed: int = key(1, ge=0, le=2**32 - 1)


@dataclass
class DspConfig:
    """The DSP's timing. latency_source = "cost_model" takes the time from the ISR's
    start to the code's write from the cycle budget of the generated C
    (host_tools.handoff.cycles) instead of latency_us."""

    latency_us: float = key(20.0, ge=0)  # gyro read to code written to the FPGA
    latency_source: LatencySource = key("given")


@dataclass
class SimConfig:
    """How the loop runs."""

    ts_s: float = key(0.001, gt=0)
    controller: ControllerName = key("float")
    plant: PlantName = key("emulated")
    carrier_trace_start_s: float = key(0.02, ge=0)
    carrier_trace_periods: int = key(6, ge=0, le=1000)  # carrier-rate trace window


@dataclass
class FirmwareConfig:
    """Fixed-point quantisation (see host_tools.design.quantize)."""

    rate_fullscale_dps: float = key(1000.0, gt=0)  # gyro full scale; the rate saturates here
    range_margin: float = key(2.0, ge=1)  # signal ranges are widened by this factor
    rel_tol: float = key(1e-6, gt=0)  # largest error of a constant, of its full scale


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
    gyro_start_s: float = key(0.0, ge=0)
    gyro_end_s: float = key(0.0, ge=0)
    gyro_value_dps: float = key(0.0)
    gyro_spike_every: int = key(50, ge=1)
    overrun_start_s: float = key(0.0, ge=0)
    overrun_end_s: float = key(0.0, ge=0)
    bus_sag_start_s: float = key(0.0, ge=0)
    bus_sag_end_s: float = key(0.0, ge=0)
    bus_sag_v: float = key(0.0, ge=0)  # the bus during the sag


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


@dataclass(frozen=True)
class KeySpec:
    """What one key allows: its type, its choices (a Literal) and its range."""

    name: str
    kind: type
    choices: tuple = ()
    ge: float | None = None
    gt: float | None = None
    le: float | None = None
    lt: float | None = None
    allowed: str = ""

    def describe(self) -> str:
        """What is allowed, in words."""
        if self.allowed:
            return self.allowed
        if self.choices:
            return ", ".join(self.choices)
        what = {int: "an integer", float: "a number", list: "a list of numbers"}[self.kind]
        lo = _bound(self.ge, ">=", self.gt, ">")
        hi = _bound(self.le, "<=", self.lt, "<")
        if lo and hi:
            if self.kind is int:
                return f"an integer from {_plain(self.ge)} to {_plain(self.le)}"
            low = f"{_plain(self.ge)} <=" if self.ge is not None else f"{_plain(self.gt)} <"
            return f"{low} {self.name.split('.')[1]} {hi}"
        return " ".join(x for x in (what, lo or hi) if x)

    def problem(self, v) -> str | None:
        """None if ``v`` is allowed, else what is allowed."""
        if self.choices:
            return None if v in self.choices else self.describe()
        vals = v if isinstance(v, list) else [v]
        if any(isinstance(x, float) and not math.isfinite(x) for x in vals):
            return "finite numbers"
        if isinstance(v, list):
            return None
        bad = (
            (self.ge is not None and v < self.ge)
            or (self.gt is not None and v <= self.gt)
            or (self.le is not None and v > self.le)
            or (self.lt is not None and v >= self.lt)
        )
        return self.describe() if bad else None


def _bound(inclusive, inclusive_op: str, strict, strict_op: str) -> str:
    """``">= 0"`` or ``"> 0"`` for the bound that is set, ``""`` for none."""
    if inclusive is not None:
        return f"{inclusive_op} {_plain(inclusive)}"
    return f"{strict_op} {_plain(strict)}" if strict is not None else ""


def _plain(v) -> str:
    """A value as a person writes it (``0.00375``, ``2e-06``, ``'zoh'``, ``[1.0, 2.0]``), never
    ``np.float64(...)``."""
    if isinstance(v, bool) or v is None:
        return str(v)
    if isinstance(v, float):
        return repr(float(v))
    if isinstance(v, int):
        return str(int(v))
    if isinstance(v, str):
        return repr(str(v))
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_plain(x) for x in v) + "]"
    return str(v)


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
                    name, kind, (), m["ge"], m["gt"], m["le"], m["lt"], m["allowed"]
                )
    return out


SPECS: dict[str, KeySpec] = _specs()
"""Every key of the configuration, by ``section.name``."""


def _bad(name: str, value, allowed: str, where: str = "") -> ConfigError:
    return ConfigError(f"config key '{name}'{where} = {_plain(value)} (allowed: {allowed})")


def _set(cfg: Config, name: str, value, source: str = "") -> None:
    where = f" in {source}" if source else ""
    parts = name.split(".")
    sections = [f.name for f in dataclasses.fields(Config)]
    if len(parts) != 2 or parts[0] not in sections:
        raise ConfigError(
            f"unknown config key '{name}'{where} (allowed sections: "
            f"{', '.join(sections)}; keys are section.name)"
        )
    if name not in SPECS:
        names = sorted(k.split(".")[1] for k in SPECS if k.startswith(parts[0] + "."))
        raise ConfigError(
            f"unknown config key '{name}'{where} (allowed in [{parts[0]}]: {', '.join(names)})"
        )
    setattr(getattr(cfg, parts[0]), parts[1], _coerce(SPECS[name], value, where))


def _coerce(spec: KeySpec, value, where: str):
    kind = spec.kind
    if isinstance(value, bool):
        raise _bad(spec.name, value, spec.describe(), where)
    if kind is float and isinstance(value, (int, float)):
        return float(value)
    if kind is int and (
        isinstance(value, int) or (isinstance(value, float) and value.is_integer())
    ):
        return int(value)
    if kind is str and isinstance(value, str):
        return value
    if (
        kind is list
        and isinstance(value, list)
        and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value)
    ):
        return [float(v) for v in value]
    raise _bad(spec.name, value, spec.describe(), where)


def _parse_value(text: str):
    """A ``--set`` value: a TOML literal (number, string, list), else a bare string."""
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text


def load_toml(path: str) -> dict:
    """Read a TOML file of at most 1 MiB; a missing, unreadable, oversized or malformed
    file raises :class:`ConfigError`."""
    try:
        with open(path, "rb") as fh:
            data = fh.read(CONFIG_FILE_MAX_BYTES + 1)
        if len(data) > CONFIG_FILE_MAX_BYTES:
            raise ConfigError(f"config file '{path}' is larger than 1 MiB (allowed: a TOML file)")
        return tomllib.loads(data.decode("utf-8"))
    except FileNotFoundError:
        raise ConfigError(f"config file '{path}' not found") from None
    except IsADirectoryError:
        raise ConfigError(f"config file '{path}' is a directory (allowed: a TOML file)") from None
    except PermissionError:
        raise ConfigError(f"config file '{path}' cannot be read (permission denied)") from None
    except OSError as exc:
        raise ConfigError(f"config file '{path}' cannot be read ({exc.strerror})") from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"config file '{path}': TOML syntax error: {exc}") from None
    except UnicodeDecodeError:
        raise ConfigError(
            f"config file '{path}' is not UTF-8 text (allowed: a TOML file)"
        ) from None


def resolve(
    preset: str | None = None,
    config_file: str | None = None,
    overrides: list[str] | None = None,
    flags: dict | None = None,
) -> Config:
    """Build and validate a configuration (defaults < preset < file < --set < flags)."""
    cfg = Config()
    file_data = load_toml(config_file) if config_file else {}
    file_preset = file_data.pop("preset", None)
    name = preset or file_preset or "proposed"
    if name not in PRESETS:
        raise ConfigError(f"unknown preset '{name}' (allowed: {', '.join(PRESETS)})")
    for sec, values in PRESETS[name].items():
        for k, v in values.items():
            _set(cfg, f"{sec}.{k}", v)
    for sec, values in file_data.items():
        if not isinstance(values, dict):
            raise ConfigError(
                f"config file '{config_file}': '{sec}' is not a [section] "
                f"(allowed top level: preset and the sections)"
            )
        for k, v in values.items():
            _set(cfg, f"{sec}.{k}", v, source=f"'{config_file}'")
    for item in overrides or []:
        if "=" not in item:
            raise ConfigError(f"--set '{item}' (allowed: section.key=value)")
        k, text = item.split("=", 1)
        _set(cfg, k.strip(), _parse_value(text.strip()), source="--set")
    for k, v in (flags or {}).items():
        if v is not None:
            _set(cfg, k, v)
    validate(cfg)
    return cfg


def with_values(cfg: Config, values: dict, source: str = "") -> Config:
    """A validated copy of ``cfg`` with ``values`` (``section.name`` to value, each coerced
    as in a file) set; ``cfg`` is left as it was. A bad key or value raises
    :class:`ConfigError` naming ``source``."""
    out = copy.deepcopy(cfg)
    for k, v in values.items():
        _set(out, k, v, source=source)
    validate(out)
    return out


def parse_value(text: str):
    """A value written on the command line: a TOML literal (number, string, list), else
    the bare text as a string."""
    return _parse_value(text)


def _check(ok: bool, name: str, value, allowed: str) -> None:
    if not ok:
        raise _bad(name, value, allowed)


def validate(cfg: Config) -> None:
    """Check every key against its :class:`KeySpec`, then the rules between keys; raise
    :class:`ConfigError` on the first bad one."""
    for name, spec in SPECS.items():
        sec, k = name.split(".")
        v = getattr(getattr(cfg, sec), k)
        why = spec.problem(v)
        if why:
            raise _bad(name, v, why)
    m, c, s, sim = cfg.model, cfg.controller, cfg.scenario, cfg.sim
    if m.num or m.den:
        _check(
            1 <= len(m.den) - 1 <= ORDER_MAX and m.den[0] == 1.0,
            "model.den",
            m.den,
            f"[1, a1, ...] with 1 to {ORDER_MAX} coefficients after the leading 1",
        )
        _check(
            1 <= len(m.num) <= ORDER_MAX + 1 and m.num[0] != 0.0,
            "model.num",
            m.num,
            f"[b0, b1, ...] with b0 != 0 and 1 to {ORDER_MAX + 1} terms",
        )
    for name, vec in (("controller.q", c.q), ("controller.eps", c.eps)):
        _check(not vec or len(vec) == c.p, name, vec, f"empty or a list of p = {c.p} numbers")
    _check(
        all(x > 0 for x in q_weights(c)),
        "controller.q",
        [float(x) for x in q_weights(c)],
        "every q_j > 0 (Q must be positive definite)",
    )
    _check(
        duration_s(cfg) >= 10 * sim.ts_s,
        "scenario.duration_s" if s.duration_s else "sim.ts_s",
        s.duration_s if s.duration_s else sim.ts_s,
        f"a run of at least 10 samples: duration {duration_s(cfg):g} s at sim.ts_s = "
        f"{sim.ts_s:g} s",
    )
    _check(
        duration_s(cfg) / sim.ts_s < 2**31 - 1,
        "scenario.duration_s",
        s.duration_s,
        "fewer than 2^31 - 1 control periods (the firmware's int32 counters of saturations "
        "and overflows must not wrap)",
    )
    _validate_faults(cfg)
    _validate_hardware(cfg)


def _validate_faults(cfg: Config) -> None:
    f = cfg.faults
    for name in ("gyro", "overrun", "bus_sag"):
        a, b = getattr(f, f"{name}_start_s"), getattr(f, f"{name}_end_s")
        _check(b >= a, f"faults.{name}_end_s", b, f"a time >= faults.{name}_start_s = {a:g} s")
    if f.gyro != "none":
        _check(
            f.gyro_end_s > f.gyro_start_s,
            "faults.gyro_end_s",
            f.gyro_end_s,
            "a time after faults.gyro_start_s (the gyro fault's window)",
        )
    if f.bus_sag_end_s > f.bus_sag_start_s:
        _check(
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
    _check(
        not active or cfg.sim.plant == "emulated",
        "sim.plant",
        cfg.sim.plant,
        "emulated (faults are injected into the emulated hardware)",
    )


def _validate_hardware(cfg: Config) -> None:
    pw, mo, gy, sim = cfg.pwm, cfg.motor, cfg.gyro, cfg.sim
    for name in ("l_h", "k_e", "k_t", "j_kgm2"):
        v = getattr(mo, name)
        if mo.parameters == "given":
            _check(v > 0, f"motor.{name}", v, "a number > 0 (motor.parameters = 'given')")
        else:
            _check(
                v == 0.0,
                f"motor.{name}",
                v,
                "0: it is derived from eq. (23) while "
                "motor.parameters = 'derived' (set it to 'given' to give every parameter)",
            )
    try:
        setup = pwm_setup(
            pw.clock_hz, pw.carrier_hz, pw.bus_v, cfg.controller.volts_per_code, 1.0 / sim.ts_s
        )
    except PwmSetupError as exc:
        raise ConfigError(str(exc)) from None
    table_mib = (setup.period_ticks + 1) * 28 * 8 / 2**20
    _check(
        table_mib <= TICK_TABLE_MAX_MIB,
        "pwm.carrier_hz",
        pw.carrier_hz,
        f"a carrier period of at most {TICK_TABLE_MAX_MIB * 2**20 // (28 * 8)} clock ticks: "
        f"{setup.period_ticks} ticks at pwm.clock_hz = {pw.clock_hz:g} need "
        f"{table_mib:.0f} MiB of exact transition tables",
    )
    _check(
        0 <= pw.dead_band_ticks < setup.tbprd,
        "pwm.dead_band_ticks",
        pw.dead_band_ticks,
        f"0 to {setup.tbprd - 1} ticks, shorter than half the carrier period",
    )
    _check(
        gy.sample_offset_us + cfg.dsp.latency_us < 1e6 * sim.ts_s,
        "dsp.latency_us",
        cfg.dsp.latency_us,
        f"sample offset + latency below the control period ({1e6 * sim.ts_s:g} us)",
    )


def q_weights(c: ControllerConfig):
    """The error weights q_1..q_p of a controller configuration."""
    return c.q if c.q else list(weights(c.p, c.q_slope, c.q_index_origin))


def eps_weights(c: ControllerConfig):
    """The correction weights eps_1..eps_p of a controller configuration."""
    return c.eps if c.eps else list(weights(c.p, c.eps_slope, c.eps_index_origin))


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
