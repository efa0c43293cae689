"""The real command line: JSON output, files, and every bad input of issue 2."""

from __future__ import annotations

import json

import numpy as np
import pytest

from gpcemu.core.metrics import METRIC_NAMES
from gpcemu.core.plan import plan
from gpcemu.output.strict_json import dumps
from gpcemu_testing import ROOT, run_cli


def test_json_is_one_object_with_config_and_metrics(cli):
    r = cli("simulate", "--scenario", "step", "--preset", "proposed", "--json")
    assert r.returncode == 0, r.stderr
    obj = json.loads(r.stdout)  # the whole of stdout is one object
    assert set(obj) == {"config", "metrics"}
    assert set(obj["metrics"]) == set(METRIC_NAMES) | {"saturations", "overflows"}
    assert obj["metrics"]["rate_amplitude_dps"] is None
    assert obj["config"]["controller"]["alpha"] == 0.73
    assert obj["config"]["controller"]["correction"] == "integral"


def test_out_writes_traces_and_plot(cli, tmp_path):
    out = tmp_path / "run"
    r = cli("simulate", "--scenario", "square", "--duration", "0.5", "--out", str(out))
    assert r.returncode == 0, r.stderr
    tr = {p.stem: np.load(p) for p in (out / "traces").glob("*.npy")}
    assert {"t_s", "rate_ref_dps", "rate_meas_dps", "code", "pred_dps", "corr_dps"} <= set(tr)
    assert tr["t_s"].size == 500
    assert (out / "plot.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_config_file_and_set_precedence(cli, tmp_path):
    f = tmp_path / "c.toml"
    f.write_text("preset = 'conventional'\n[controller]\nalpha = 0.6\np = 8\n")
    r = cli("simulate", "--config", str(f), "--set", "controller.p=5", "--json")
    cfg = json.loads(r.stdout)["config"]["controller"]
    assert (cfg["alpha"], cfg["p"], cfg["correction"]) == (0.6, 5, "none")


BAD = [
    (["--set", "controller.alfa=0.5"], "controller.alfa"),
    (["--set", "controller.alpha=1.0"], "0 < alpha < 1"),
    (["--set", "controller.alpha=0"], "0 < alpha < 1"),
    (["--set", "controller.p=0"], "controller.p"),
    (["--set", "controller.p=17"], "1 to 16"),
    (["--set", "controller.lam=-1e-6"], "0 <= lam"),
    (["--set", "controller.q=[1.0, 2.0]"], "controller.q"),
    (["--set", "controller.eps=[1, 2, 3, 4, 5, 6, 7]"], "controller.eps"),
    (["--set", "controller.alpha=nan"], "finite"),
    (["--set", "plant.tm_s=inf"], "finite"),
    (["--scenario", "spiral"], "step, square, rocking"),
    (["--preset", "best"], "conventional, eps1.7, proposed"),
    (["--set", "controller.p='six'"], "controller.p"),
    (["--set", "noequals"], "section.key=value"),
    (["--duration", "abc"], "--duration"),
    (["--plant", "analog"], "--plant analog"),
    # the emulated hardware
    (["--set", "pwm.carrier_hz=30000.0"], "pwm.carrier_hz"),
    (["--set", "motor.r_ohm=0.0"], "motor.r_ohm"),
    (["--set", "motor.r_ohm=-1.0"], "motor.r_ohm"),
    (
        [
            "--set",
            "motor.parameters='given'",
            "--set",
            "motor.l_h=-0.01",
            "--set",
            "motor.k_e=4.0",
            "--set",
            "motor.k_t=4.0",
            "--set",
            "motor.j_kgm2=1.0",
        ],
        "motor.l_h",
    ),
    (
        [
            "--set",
            "motor.parameters='given'",
            "--set",
            "motor.l_h=0.01",
            "--set",
            "motor.k_e=4.0",
            "--set",
            "motor.k_t=4.0",
            "--set",
            "motor.j_kgm2=0.0",
        ],
        "motor.j_kgm2",
    ),
    (["--set", "motor.j_kgm2=2.0"], "motor.parameters"),
    (["--set", "pwm.dead_band_ticks=6000"], "pwm.dead_band_ticks"),
    (["--set", "gyro.arw_deg_rth=-0.1"], "gyro.arw_deg_rth"),
    (["--set", "dsp.latency_us=2000.0"], "dsp.latency_us"),
    (["--set", "pwm.modulation='tripolar'"], "bipolar, unipolar"),
]


@pytest.mark.parametrize("args,needle", BAD)
def test_bad_input_is_one_line_exit_2_no_files(cli, tmp_path, args, needle):
    out = tmp_path / "out"
    r = cli("simulate", *args, "--out", str(out))
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("gpcemu: error:"), r.stderr
    assert needle in lines[0]
    assert "Traceback" not in r.stderr and r.stdout == ""
    assert not out.exists()


def test_toml_syntax_error_names_the_position(cli, tmp_path):
    f = tmp_path / "bad.toml"
    f.write_text("[controller]\nalpha = = 0.5\n")
    r = cli("simulate", "--config", str(f), "--out", str(tmp_path / "o"))
    assert r.returncode == 2
    assert "bad.toml" in r.stderr and "line 2" in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "o").exists()


def test_unknown_key_in_file_names_file_and_key(cli, tmp_path):
    f = tmp_path / "c.toml"
    f.write_text("[plant]\nresistance = 2.0\n")
    r = cli("simulate", "--config", str(f))
    assert r.returncode == 2 and "plant.resistance" in r.stderr and "c.toml" in r.stderr


def test_missing_config_file(cli, tmp_path):
    r = cli("simulate", "--config", str(tmp_path / "nope.toml"))
    assert r.returncode == 2 and "not found" in r.stderr


def test_out_that_is_a_file(cli, tmp_path):
    f = tmp_path / "file"
    f.write_text("x")
    r = cli("simulate", "--out", str(f))
    assert r.returncode == 2 and "is a file" in r.stderr and f.read_text() == "x"


def test_configs_paper_toml_lists_every_key_of_the_schema():
    """Derived from the schema, so that a key added later is missed here, not there."""
    import tomllib

    from gpcemu.core.schema import SPECS

    data = tomllib.loads((ROOT / "configs" / "paper.toml").read_text())
    listed = {f"{sec}.{k}" for sec, vals in data.items() if isinstance(vals, dict) for k in vals}
    assert sorted(set(SPECS) - listed) == [] and sorted(listed - set(SPECS)) == []


def test_configs_paper_toml_is_the_default_configuration(tmp_path):
    from gpcemu.core.config import Config, dump_toml, resolve
    from gpcemu_testing import ROOT

    assert resolve(config_file=str(ROOT / "configs" / "paper.toml")) == Config()
    f = tmp_path / "round.toml"
    f.write_text(dump_toml(Config()))
    assert resolve(config_file=str(f)) == Config()


def _strict(text: str):
    """Parse JSON refusing NaN and Infinity (Python's json accepts them by default)."""

    def refuse(name):
        raise ValueError(f"not JSON: {name}")

    return json.loads(text, parse_constant=refuse)


def test_zero_set_point_is_regulation_not_an_error(cli):
    r = cli("simulate", "--set", "scenario.step_dps=0", "--controller", "fixed", "--json")
    assert r.returncode == 0, r.stderr
    m = _strict(r.stdout)["metrics"]
    for k in ("rise_time_ms", "settling_time_2pct_ms", "overshoot_pct"):
        assert m[k] is None  # relative to a step that is not there
    assert m["iae"] >= 0.0 and m["itse"] >= 0.0 and m["code_peak"] <= 12000


def test_json_output_is_strict_and_names_what_was_not_finite():
    text = dumps(
        {
            "metrics": {"itse": float("inf"), "iae": float("nan"), "ok": 1.5},
            "rows": [1.0, float("-inf")],
        }
    )
    obj = _strict(text)
    assert obj["metrics"] == {"itse": None, "iae": None, "ok": 1.5}
    assert obj["rows"] == [1.0, None]
    assert obj["non_finite"] == {"metrics.itse": "inf", "metrics.iae": "nan", "rows[1]": "-inf"}
    assert "non_finite" not in _strict(dumps({"a": 1.0}))


@pytest.mark.parametrize(
    "sets",
    [
        ["pwm.carrier_hz=1000"],
        ["pwm.carrier_hz=100000"],
        ["sim.ts_s=0.0001", "scenario.duration_s=0.2"],
        ["sim.ts_s=0.01", "scenario.duration_s=1.0"],
    ],
)
def test_physically_legitimate_carriers_and_periods_run(cli, sets):
    """Issue 10: a 1 kHz to 100 kHz carrier and a 0.1 ms to 10 ms control period work
    (the 1 kHz carrier used to fail an internal check of the tick tables)."""
    args = [x for s in sets for x in ("--set", s)]
    r = cli("simulate", "--controller", "fixed", *args, "--json")
    assert r.returncode == 0, r.stderr
    m = json.loads(r.stdout)["metrics"]
    assert m["overflows"] == 0 and m["code_peak"] <= 12000


def test_a_run_shorter_than_ten_samples_is_refused_naming_the_key(cli):
    r = cli("simulate", "--set", "sim.ts_s=1")
    assert r.returncode == 2 and "sim.ts_s" in r.stderr and "10 samples" in r.stderr


def test_limits_that_are_real(cli):
    """A run whose counters could wrap, and a carrier whose exact tables would not fit the
    machine, are refused up front, naming the key and the estimate."""
    r = cli("simulate", "--set", "sim.ts_s=0.0001", "--duration", "2592000")
    assert r.returncode == 2 and "2^31" in r.stderr
    r = cli(
        "simulate",
        *("--set", "sim.ts_s=0.01", "--set", "pwm.clock_hz=1e9"),
        "--set",
        "pwm.carrier_hz=100",
    )
    assert r.returncode == 2 and "MiB" in r.stderr and "pwm.carrier_hz" in r.stderr


def test_an_endless_or_unreadable_config_file_is_one_line(cli, tmp_path):
    r = cli("simulate", "--config", "/dev/zero")  # used to be read without limit
    assert r.returncode == 2 and "larger than 1 MiB" in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1
    d = tmp_path / "dir.toml"
    d.mkdir()
    r = cli("simulate", "--config", str(d))
    assert r.returncode == 2 and "is a directory" in r.stderr


def test_a_code_outside_its_16_bits_is_an_error_never_a_metric():
    from gpcemu.core.config import resolve
    from gpcemu.core.simulate import CODE_MAX, _finish
    from gpcemu.output.errors import InvariantError

    p = plan(resolve())
    ctrl = p.controller()
    assert _finish(p, ctrl, {"code_peak": float(CODE_MAX)})["code_peak"] == CODE_MAX
    for bad in (CODE_MAX + 1.0, float("nan"), 9.22e18, None):
        with pytest.raises(InvariantError, match="outside its 16 bits"):
            _finish(p, ctrl, {"code_peak": bad})


def test_the_text_report_names_what_was_not_finite():
    from gpcemu.cli.common import metric_lines

    lines = metric_lines({"iae": 0.5, "itse": float("nan"), "code_peak": 3.0})
    assert lines[1].split() == ["itse", "-"]
    assert lines[-1] == "  non_finite: itse nan"
    assert "non_finite" not in "".join(metric_lines({"iae": 0.5}))


def test_the_version_is_stated_once():
    """``gpcemu --version`` and every manifest say pyproject.toml's version."""
    import tomllib

    from gpcemu.version import version

    stated = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["version"]
    r = run_cli("--version")
    assert r.returncode == 0 and r.stdout.strip() == f"gpcemu {stated}" == f"gpcemu {version()}"
