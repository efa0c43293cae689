"""Generated C: API contract, determinism, rules, SIL bit-exactness, bundle, cycle counts."""

from __future__ import annotations

import ctypes
import json
import os
import re
import shutil
import subprocess
from functools import cache

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gpcemu.core.config import resolve
from gpcemu.handoff import cbuild, sil
from gpcemu.handoff.arithmetic import ARITHMETICS, CDesign
from gpcemu.handoff.bundle import write_bundle
from gpcemu.handoff.codegen import OPS, generate
from gpcemu.handoff.cycles import count_ops
from gpcemu.handoff.digest import digest_words, state_digests, vectors_header
from gpcemu.handoff.replay import states_from_reset
from gpcemu.handoff.vectors import limit_inputs, vector_text
from gpcemu_firmware import layout as L
from gpcemu_testing import run_cli
from gpcemu_testing.c_text import preprocessed
from gpcemu_testing.designs import q_words, qp_words

DESIGNS = {
    "proposed": ("proposed", []),
    "conventional": ("conventional", []),
    "p1": ("proposed", ["controller.p=1"]),
    "p16": ("proposed", ["controller.p=16"]),
    "current": ("proposed", ["controller.correction='current'"]),
    "zoh": ("proposed", ["model.discretization='zoh'"]),
    "qp": ("proposed", ["controller.constraints='qp'", "controller.envelope='step'"]),
    "qp-p1-limit": (
        "proposed",
        [
            "controller.constraints='qp'",
            "controller.p=1",
            "controller.rate_limit_dps=20",
            "controller.qp_iterations=12",
        ],
    ),
    "qp-p16": (
        "proposed",
        ["controller.constraints='qp'", "controller.p=16", "controller.qp_iterations=12"],
    ),
}


@cache
def qz_of(name):
    preset, sets = DESIGNS[name]
    return q_words(resolve(preset, overrides=sets))


@cache
def qq_of(name):
    """The constrained step's quantisation of a design, None for the clamp step."""
    preset, sets = DESIGNS[name]
    cfg = resolve(preset, overrides=sets)
    return qp_words(cfg, qz_of(name)) if cfg.controller.constraints == "qp" else None


def design_of(name) -> CDesign:
    """The Q-format C design of a design name."""
    return CDesign.fixed(qz_of(name), qq_of(name))


@cache
def lib_of(name):
    return cbuild.build(design_of(name))


def strip_comments(c: str) -> str:
    return re.sub(r"/\*.*?\*/", "", c, flags=re.S)


@pytest.mark.parametrize("name", list(DESIGNS))
def test_generated_c_keeps_the_rules(name):
    """The rules on the C the Q-format bundle compiles (``gpc_ctrl.c`` with its headers,
    preprocessed: the one text holds the single-precision solver too, for the other
    arithmetic), and the includes on every file as written."""
    files = generate(design_of(name))
    for fname in ("gpc_ctrl.c", "gpc_arith.h", "gpc_ctrl.h", "gpc_params.h"):
        assert not re.search(r"#include\s*<(?!stdint\.h|stddef\.h|stdbool\.h)", files[fname])
    for code in (preprocessed(files), strip_comments(files["gpc_params.h"])):
        for banned in (
            r"\bfloat\b",
            r"\bdouble\b",
            r"\bmalloc\b",
            r"\bcalloc\b",
            r"\bfree\b",
            r"\b(int|long|short|char|unsigned)\b\s+\w",
            r"[^/*]/[^/*]",
            r"%",
            r"<<\s*-",
        ):
            assert not re.search(banned, code), banned
    c = preprocessed(files)
    # no recursion: no function calls itself
    for fn in re.findall(r"^\w[\w\s\*]*\b(\w+)\(([^;{]*)\)\s*\{", c, flags=re.M):
        body = c.split(fn[0] + "(", 1)[1]
        body = body[body.index("{") :]
        depth, end = 0, 0
        for i, ch in enumerate(body):
            depth += ch == "{"
            depth -= ch == "}"
            if depth == 0:
                end = i
                break
        assert not re.search(rf"\b{fn[0]}\(", body[1:end]), fn[0]


def test_api_contract():
    files = generate(design_of("proposed"))
    h = files["gpc_ctrl.h"]
    assert "int32_t gpc_step(gpc_state_t *s, int32_t rate_meas, int32_t rate_ref);" in h
    assert "void gpc_init(gpc_state_t *s);" in h
    qz = qz_of("proposed")
    assert f"#define GPC_RATE_Q {qz.qy}" in h and f"#define GPC_CODE_Q {qz.qu}" in h
    p = files["gpc_params.h"]
    for k in qz.constants["k"].stored:
        assert f"INT32_C({int(k)})" in p
    assert "0.73 in Q31" in p


def test_generation_is_deterministic(tmp_path):
    a, b = generate(design_of("proposed")), generate(CDesign.fixed(q_words(resolve("proposed"))))
    assert a == b
    write_bundle(resolve("proposed"), str(tmp_path / "one"))
    write_bundle(resolve("proposed"), str(tmp_path / "two"))
    one = sorted(p.relative_to(tmp_path / "one") for p in (tmp_path / "one").rglob("*"))
    assert one == sorted(p.relative_to(tmp_path / "two") for p in (tmp_path / "two").rglob("*"))
    for f in one:
        if (tmp_path / "one" / f).is_file():
            assert (tmp_path / "one" / f).read_bytes() == (tmp_path / "two" / f).read_bytes(), f


@pytest.mark.parametrize("name", list(DESIGNS))
def test_strict_compile_and_closed_loop_sil(name):
    preset, sets = DESIGNS[name]
    cfg = resolve(
        preset,
        overrides=sets,
        flags={"scenario.name": "rocking", "sim.plant": "ideal", "sim.controller": "fixed"},
    )
    first, bad, codes = sil.closed_loop(lib_of(name), cfg)
    assert (first, bad) == (-1, 0)
    assert np.abs(codes).max() > 0


I32 = st.one_of(
    st.integers(-(2**31), 2**31 - 1),
    st.sampled_from([-(2**31), 2**31 - 1, 0, 1, -1]),
    st.integers(-(2**22), 2**22),
)


@settings(max_examples=60, deadline=None)
@given(st.sampled_from(list(DESIGNS)), st.lists(st.tuples(I32, I32), min_size=1, max_size=400))
def test_c_equals_numba_on_random_sequences_at_the_limits(name, seq):
    qz, cs = qz_of(name), lib_of(name)
    meas = np.array([a for a, _ in seq], dtype=np.int32)
    ref = np.array([b for _, b in seq], dtype=np.int32)
    cst = cs.new_state()
    code_c, pred_c = cs.run(cst, meas, ref)
    qq = qq_of(name)
    code_n, states = states_from_reset(qz.prm, qq.prm if qq is not None else None, meas, ref)
    np.testing.assert_array_equal(code_c, code_n)
    np.testing.assert_array_equal(pred_c, states[:, L.ST_PRED])
    words = cbuild.state_map(cs.na1, cs.nb, cs.qp_p)
    words = words[words >= 0]
    np.testing.assert_array_equal(
        cbuild.c_state_as_layout(cst, cs.na1, cs.nb, cs.qp_p)[words], states[-1][words]
    )


@pytest.mark.slow
def test_gpcemu_sil_a_million_steps_no_mismatch(cli):
    r = cli("sil", "--steps", "1000000", "--json")
    assert r.returncode == 0, r.stderr
    res = json.loads(r.stdout)
    assert res["steps"] >= 1_000_000 and res["mismatches"] == 0
    assert res["presets"] == ["conventional", "eps1.7", "proposed", "proposed-qp"]
    assert res["scenarios"] == ["step", "square", "rocking"]
    assert res["plants"] == ["emulated", "ideal"]
    assert {p["what"] for p in res["parts"]} >= {"rocking/emulated", "square/ideal", "limits"}


@pytest.fixture(scope="module")
def bundle(tmp_path_factory):
    d = tmp_path_factory.mktemp("bundle") / "gpc"
    r = run_cli("codegen", "--preset", "proposed", "--out", str(d))
    assert r.returncode == 0, r.stderr
    return d


def test_bundle_make_test_passes(bundle):
    r = subprocess.run(["make", "-C", str(bundle), "test"], capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
    n = sum(1 for line in (bundle / "vectors.txt").read_text().splitlines() if line[:1] == "V")
    assert f"PASS: {n} vectors" in r.stdout and n > 9000
    for f in (
        "README.md",
        "gpc_ctrl.c",
        "gpc_ctrl.h",
        "gpc_params.h",
        "gpc_test_driver.c",
        "Makefile",
        "vectors.txt",
    ):
        assert (bundle / f).exists()


def test_bundle_under_sanitizers(bundle, tmp_path):
    d = tmp_path / "asan"
    shutil.copytree(bundle, d)
    flags = (
        "CFLAGS=-std=c99 -O2 -g -Wall -Wextra -Werror -pedantic "
        "-fsanitize=undefined,address -fno-sanitize-recover"
    )
    r = subprocess.run(
        ["make", "-C", str(d), "clean", "test", flags], capture_output=True, text=True
    )
    assert r.returncode == 0, r.stdout + r.stderr
    assert "PASS" in r.stdout and "runtime error" not in r.stderr


def test_bundle_driver_reports_the_first_mismatch(bundle, tmp_path):
    d = tmp_path / "bad"
    shutil.copytree(bundle, d)
    lines = (d / "vectors.txt").read_text().splitlines()
    i = next(k for k, line in enumerate(lines) if line.startswith("V"))
    v = lines[i].split()
    lines[i] = f"V {v[1]} {v[2]} {int(v[3]) + 1} {v[4]}"
    (d / "vectors.txt").write_text("\n".join(lines) + "\n")
    r = subprocess.run(["make", "-C", str(d), "test"], capture_output=True, text=True)
    assert r.returncode != 0 and "FAIL at vector 1:" in r.stdout


def test_bundle_driver_checks_the_state_after_every_call(bundle, tmp_path):
    """A vector whose code is right but whose state after the call is not (a
    corrupted digest, as a wrong state word would give) fails, naming the state."""
    d = tmp_path / "bad_state"
    shutil.copytree(bundle, d)
    lines = (d / "vectors.txt").read_text().splitlines()
    i = [k for k, line in enumerate(lines) if line.startswith("V")][500]
    v = lines[i].split()
    lines[i] = f"V {v[1]} {v[2]} {v[3]} {(int(v[4]) + 1) % 2**32}"
    (d / "vectors.txt").write_text("\n".join(lines) + "\n")
    r = subprocess.run(["make", "-C", str(d), "test"], capture_output=True, text=True)
    assert r.returncode != 0 and "FAIL at vector 501: the state" in r.stdout


def test_digest_matches_an_independent_fnv1a():
    """The vectors' digest against FNV-1a written out byte by byte in plain Python."""
    rng = np.random.default_rng(0)
    words = rng.integers(-(2**31), 2**31, (20, 12))
    for row, got in zip(words.tolist(), digest_words(words).tolist()):
        h = 0x811C9DC5
        for w in row:
            for byte in (w & 0xFFFFFFFF).to_bytes(4, "little"):
                h = ((h ^ byte) * 0x01000193) % 2**32
        assert got == h


@pytest.mark.parametrize("name", ["p1", "proposed"])
def test_op_counts_equal_gcov_call_counts(name, tmp_path):
    """The instrumented counts against an independent count: gcov's call counts of the
    same C built with coverage, over the same inputs."""
    qz = qz_of(name)
    meas, ref = limit_inputs(50, qz, seed=3)
    counts = count_ops(qz, meas, ref)
    cbuild.write_sources(CDesign.fixed(qz), str(tmp_path))
    code, states = states_from_reset(qz.prm, None, meas, ref)
    text = vector_text([(meas, ref, code, state_digests(states, qz.prm))], CDesign.fixed(qz))
    (tmp_path / "v.txt").write_text(text)
    (tmp_path / "gpc_vectors.h").write_text(vectors_header(text))  # the driver's evidence
    exe = tmp_path / "cov"
    for src in ("gpc_ctrl.c", "gpc_test_driver.c"):
        subprocess.run(
            ["gcc", "-std=c99", "-O0", "--coverage", "-c", src], cwd=tmp_path, check=True
        )
    subprocess.run(
        ["gcc", "--coverage", "-o", str(exe), "gpc_ctrl.o", "gpc_test_driver.o"],
        cwd=tmp_path,
        check=True,
    )
    r = subprocess.run([str(exe), "v.txt"], cwd=tmp_path, capture_output=True, text=True)
    assert "PASS: 50 vectors" in r.stdout
    subprocess.run(
        ["gcov", "-b", "-o", ".", "gpc_ctrl.c"], cwd=tmp_path, capture_output=True, check=True
    )
    # the step's functions, and its primitives' (gpc_arith.h, a file of its own to gcov)
    text = "".join(f.read_text() for f in sorted(tmp_path.glob("*.gcov")))
    calls = {m[0]: int(m[1]) for m in re.findall(r"function (\w+) called (\d+)", text)}
    steps = calls["gpc_step"]
    assert steps == 50
    for op, fn in (
        ("mac", "gpc_mac"),
        ("mul", "gpc_mul"),
        ("shift", "gpc_shr"),
        ("clamp", "gpc_clamp"),
    ):
        assert calls[fn] == counts[op] * steps, (op, calls[fn], counts[op], steps)
    assert set(counts) == set(OPS)


def test_codegen_bad_input(cli, tmp_path):
    f = tmp_path / "file"
    f.write_text("x")
    r = cli("codegen", "--out", str(f))
    assert r.returncode == 2 and "is a file" in r.stderr and f.read_text() == "x"
    d = tmp_path / "nq"
    r = cli("codegen", "--set", "firmware.rel_tol=1e-10", "--out", str(d))
    assert r.returncode == 2 and "rel_tol" in r.stderr and not d.exists()
    assert len(r.stderr.strip().splitlines()) == 1
    d = tmp_path / "f32"  # its saturation count is a single: 2^24 periods are refused
    r = cli(
        "codegen", "--controller", "float32", "--set", "scenario.duration_s=20000", "--out", str(d)
    )
    assert r.returncode == 2 and "float32" in r.stderr and not d.exists()
    assert len(r.stderr.strip().splitlines()) == 1
    assert not [p for p in os.listdir(tmp_path) if p.startswith(".gpcemu-")]


def test_sil_on_the_emulated_hardware_and_it_can_fail(tmp_path):
    """The C step drives the emulated loop with no mismatch; a C step that floors its
    shifts instead of rounding them (a typical porting slip) is caught."""
    cfg = resolve(
        "proposed",
        flags={"scenario.name": "rocking", "sim.controller": "fixed", "scenario.duration_s": 2.0},
    )
    qz = qz_of("proposed")
    first, bad, codes = sil.emulated_closed_loop(lib_of("proposed"), cfg)
    assert (first, bad) == (-1, 0) and np.abs(codes).max() > 0
    cbuild.write_sources(CDesign.fixed(qz), str(tmp_path))
    src = tmp_path / "gpc_arith.h"  # the Q-format primitives
    text = src.read_text()
    assert "x + ((INT64_C(1) << s) >> 1)" in text
    src.write_text(text.replace("x + ((INT64_C(1) << s) >> 1)", "x"))
    broken = cbuild.CStep(
        ctypes.CDLL(cbuild.compile_library(str(tmp_path))),
        ARITHMETICS["fixed"],
        lib_of("proposed").na1,
        lib_of("proposed").nb,
    )
    first, bad, _ = sil.emulated_closed_loop(broken, cfg)
    assert bad > 0 and first >= 0


def test_a_missing_compiler_is_one_line_not_a_traceback(cli, monkeypatch):
    monkeypatch.setenv("PATH", "/nonexistent")
    r = cli("sil", "--steps", "1000")
    assert r.returncode == 1 and r.stderr.strip() == (
        "gpcemu: error: gcc not found: the C handoff is built and checked with it (install gcc)"
    )
