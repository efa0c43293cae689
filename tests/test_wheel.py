"""gpcemu as a user installs it: a wheel built from the tracked files, installed into a
fresh virtual environment, run from an empty folder outside the repository.

The fresh environment has no gpcemu but the wheel's: its dependencies come from the
suite's own environment through a path file (a plain path: that environment's editable
finder is not loaded), so nothing of the checkout is importable there. What the README
shows a new user runs there: ``gpcemu simulate`` (on the defaults and on the shipped
``hardware`` configuration), ``gpcemu codegen`` and the bundle's ``make test``, ``gpcemu
hdl`` and the bundle's ``make test-vectors``, and the library's ``from gpcemu import api``.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import sysconfig
import zipfile
from pathlib import Path

import pytest

from gpcemu_testing import ROOT

pytestmark = [pytest.mark.slow, pytest.mark.processes]

TOP_LEVEL = {"gpcemu", "gpcemu_emulator", "gpcemu_firmware"}
"""The wheel's import names: nothing else at the top of site-packages."""


def _run(cmd: list[str], cwd: Path, env: dict, timeout: float = 900) -> str:
    p = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout)
    assert p.returncode == 0, f"{' '.join(cmd)}: exit {p.returncode}\n{p.stdout}\n{p.stderr}"
    return p.stdout


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    """``(venv, env, empty folder)``: the wheel installed into a fresh environment."""
    base = tmp_path_factory.mktemp("wheel")
    src = base / "src"
    tracked = subprocess.run(
        ["git", "ls-files", "-z", "--cached", "--others", "--exclude-standard"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        check=True,
    ).stdout.split("\0")
    for rel in filter(None, tracked):
        here = ROOT / rel
        if not here.exists() and not here.is_symlink():  # deleted, not yet committed
            continue
        (src / rel).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(here, src / rel, follow_symlinks=False)
    dist = base / "dist"
    pip = [sys.executable, "-m", "pip"]
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    _run(
        [*pip, "wheel", "--no-deps", "--no-build-isolation", "-q", "-w", str(dist), str(src)],
        base,
        env,
    )
    (wheel,) = dist.glob("gpcemu-*.whl")
    venv = base / "venv"
    _run([sys.executable, "-m", "venv", "--without-pip", str(venv)], base, env)
    python = venv / "bin" / "python"
    site = Path(
        _run(
            [str(python), "-c", "import sysconfig; print(sysconfig.get_path('purelib'))"], base, env
        ).strip()
    )
    (site / "suite_dependencies.pth").write_text(sysconfig.get_path("purelib") + "\n")
    _run([*pip, "--python", str(python), "install", "--no-deps", "-q", str(wheel)], base, env)
    empty = base / "empty"
    empty.mkdir()
    env = {
        **env,
        "PATH": f"{venv / 'bin'}{os.pathsep}{env.get('PATH', '')}",
        "NUMBA_CACHE_DIR": str(base / "numba-cache"),
    }
    return {"venv": venv, "site": site, "wheel": wheel, "env": env, "cwd": empty}


def test_the_wheel_holds_only_gpcemu_names_and_its_data(installed):
    names = zipfile.ZipFile(installed["wheel"]).namelist()
    top = {n.split("/")[0] for n in names if not n.split("/")[0].endswith(".dist-info")}
    assert top == TOP_LEVEL
    for data in (
        "gpcemu/handoff/templates/gpc_ctrl.c",
        "gpcemu/handoff/templates/gpc_arith_f32.h",
        "gpcemu/targets/avr/port_avr.c",
        "gpcemu/targets/cortex_m4/mps2.ld",
        "gpcemu/targets/eva/eva_main.c",
        "gpcemu/fpga/templates/gpc_pwm.v",
        "gpcemu/configs/hardware.toml",
        "gpcemu/configs/paper.toml",
    ):
        assert data in names, data
    installed_top = {p.name for p in installed["site"].iterdir()}
    assert not installed_top & {"firmware", "emulator", "host_tools", "tests"}


def test_the_installed_gpcemu_runs_outside_the_checkout(installed):
    env, cwd = installed["env"], installed["cwd"]
    where = _run(
        [
            "python",
            "-c",
            "import gpcemu, gpcemu_emulator, gpcemu_firmware as f; "
            "print(gpcemu.__file__, f.__file__)",
        ],
        cwd,
        env,
    )
    assert str(ROOT) not in where and str(installed["site"]) in where, where
    plain = json.loads(_run(["gpcemu", "simulate", "--duration", "0.3", "--json"], cwd, env))
    rig = json.loads(
        _run(
            ["gpcemu", "simulate", "--config", "hardware", "--duration", "0.3", "--json"], cwd, env
        )
    )
    assert plain["config"]["pwm"]["dead_band_ticks"] == 0
    assert rig["config"]["pwm"]["dead_band_ticks"] == 100
    assert rig["config"]["gyro"]["arw_deg_rth"] == 0.05
    code = (
        "from gpcemu import api; cfg = api.config('proposed', values={'controller.p': 8}); "
        "run = api.simulate(cfg); print(run.traces['code'].size, "
        "run.metrics['overshoot_pct'] < 25)"
    )
    assert _run(["python", "-c", code], cwd, env).split() == ["300", "True"]
    _run(["gpcemu", "codegen", "--out", "c"], cwd, env)
    assert "PASS" in _run(["make", "-C", "c", "test"], cwd, env)
    assert not list(cwd.glob("*/__pycache__")), "the run wrote caches into the user's folder"


@pytest.mark.toolchain
@pytest.mark.skipif(
    shutil.which("iverilog") is None or shutil.which("verilator") is None,
    reason="needs iverilog and verilator (make setup-tools)",
)
def test_the_installed_hdl_bundle_tests_itself(installed):
    env, cwd = installed["env"], installed["cwd"]
    carrier = ["--set", "pwm.carrier_hz=1e6"]  # 100 ticks a period: a short simulation
    _run(["gpcemu", "hdl", "--out", "hdl", "--periods", "500", *carrier], cwd, env)
    assert "PASS" in _run(["make", "-C", "hdl", "test-vectors"], cwd, env)
