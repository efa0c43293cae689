"""The C handoff where it will run: an ATmega2560 in simavr, a Cortex-M4 in QEMU, and
Frama-C's proof of no run-time error; each with a planted fault that must be caught.
Every Q-format kit bit-exact on the AVR, its cycles against the model, is checked on
``make bench``'s run of it (``tests/host_tools/experiments/test_bench.py``)."""

from __future__ import annotations

import pytest

from gpcemu.core.config import resolve
from gpcemu.handoff.bundle import write_bundle
from gpcemu.targets import avr_sim, common, m4_qemu
from gpcemu.targets.prove import MACHDEPS, PRECISIONS, missing_frama_c, prove
from gpcemu.targets.run import BUNDLES

pytestmark = pytest.mark.toolchain

AVR_MISSING = common.missing(common.AVR_TOOLS)
ARM_MISSING = common.missing(common.ARM_TOOLS)
needs_avr = pytest.mark.skipif(
    bool(AVR_MISSING),
    reason=f"AVR toolchain not installed ({', '.join(AVR_MISSING)}): make setup-tools",
)
needs_arm = pytest.mark.skipif(
    bool(ARM_MISSING),
    reason=f"ARM toolchain not installed ({', '.join(ARM_MISSING)}): make setup-tools",
)
needs_frama_c = pytest.mark.skipif(
    missing_frama_c(), reason="frama-c not installed: make setup-tools"
)


QP_P1 = (
    "proposed",
    [
        "controller.constraints=qp",
        "controller.envelope=step",
        "controller.p=1",
        "controller.qp_iterations=12",
    ],
)
"""The constrained step at its shortest horizon."""
QP_P1_F32 = ("proposed", [*QP_P1[1], "sim.controller=float32"])
"""The same in single precision."""
EVA_CASES = [
    (name, machdep)
    for name in [n for n in BUNDLES if not n.endswith("qp")] + ["proposed-qp-p1", "float32-qp-p1"]
    for machdep in MACHDEPS
]
"""Every bundle ``make targets`` runs, on both machine models, with the constrained step
at p = 1 in place of p = 6 (about 20 s a proof, which ``make targets`` runs)."""


@pytest.fixture(scope="module")
def bundles(tmp_path_factory):
    """Every bundle ``make targets`` runs, and the constrained one at p = 1, written once
    for this module."""
    out = {}
    extra = {"proposed-qp-p1": QP_P1, "float32-qp-p1": QP_P1_F32}
    for name, (preset, sets) in {**BUNDLES, **extra}.items():
        d = tmp_path_factory.mktemp("bundles") / name
        write_bundle(resolve(preset, overrides=sets), str(d))
        out[name] = d
    return out


def corrupt(text: str, k: int) -> str:
    """The vectors with the state digest of the k-th vector changed."""
    lines = text.splitlines()
    i = [n for n, line in enumerate(lines) if line.startswith("V")][k]
    v = lines[i].split()
    lines[i] = " ".join(v[:4] + [str((int(v[4]) + 1) % 2**32)])
    return "\n".join(lines) + "\n"


def n_vectors(bundle) -> int:
    return sum(1 for line in (bundle / "vectors.txt").read_text().splitlines() if line[:1] == "V")


# The kit of every Q-format bundle on the AVR, bit-exact, its cycles against the model: the
# suite's one run of it is make bench's (tests/host_tools/experiments/test_bench.py, the
# AVR rows), which runs the same kits the same way; this module runs the AVR for what
# only it checks (corrupted and short tables).


@needs_arm
@pytest.mark.parametrize("name", list(BUNDLES))
def test_cortex_m4_runs_the_bundles_own_driver_and_kit_bit_exact(bundles, tmp_path, name):
    res = m4_qemu.run_cortex_m4(bundles[name], tmp_path)
    assert res["passed"] and res["exit_code"] == 0 and res["vectors"] == n_vectors(bundles[name])
    k = res["kit"]
    assert k["passed"] and k["exit_code"] == 0 and k["table_ok"]
    assert k["vectors"] == k["expected"] == n_vectors(bundles[name]) and k["mismatches"] == 0
    assert res["library_calls"] == []  # gpc_ctrl.o calls nothing
    if name.startswith("float32"):  # on the FPU: single precision, no division, double, call
        assert res["target"] == "cortex-m4f-mps2-an386"
        assert (
            res["object"]["forbidden"] == [] and res["object"]["single_precision_instructions"] > 20
        )


@needs_arm
def test_the_m4f_without_flush_to_zero_fails_the_single_precision_vectors(bundles, tmp_path):
    """The step built for an FPU that flushes (GPC_FPU_FTZ), on one that does not: the
    vectors' subnormal results are then kept, and a state differs."""
    res = m4_qemu.run_cortex_m4(bundles["float32"], tmp_path, fpu_ftz=False)
    assert not res["passed"] and res["exit_code"] == 1 and res["first_mismatch"] is not None
    assert not res["kit"]["passed"] and res["kit"]["first_mismatch"] == res["first_mismatch"]


def test_the_object_check_sees_a_division_and_a_double(tmp_path):
    """:func:`m4_qemu.object_check`'s pattern on the mnemonics it must refuse."""
    bad = ["vdiv.f32", "vsqrt.f32", "vmul.f64", "vcvt.f64.f32", "sdiv", "udiv"]
    good = ["vmul.f32", "vadd.f32", "vcvt.s32.f32", "vcmpe.f32", "bx", "ble.n", "bl", "vmov"]
    assert all(m4_qemu.FORBIDDEN_M4F.search(m) for m in bad)
    assert not any(m4_qemu.FORBIDDEN_M4F.search(m) for m in good)


@needs_avr
@needs_arm
def test_a_corrupted_vector_is_caught_on_each_target(bundles, tmp_path):
    bad = corrupt((bundles["proposed"] / "vectors.txt").read_text(), 4321)
    avr = avr_sim.run_avr(bundles["proposed"], tmp_path / "avr", vectors=bad)
    assert not avr["passed"] and avr["first_mismatch"] == 4322 and avr["what"] == "state"
    m4 = m4_qemu.run_cortex_m4(bundles["proposed"], tmp_path / "m4", vectors=bad)
    assert not m4["passed"] and m4["exit_code"] == 1 and m4["first_mismatch"] == 4322
    assert (m4["kit"]["first_mismatch"], m4["kit"]["what"]) == (4322, "state")


@needs_avr
@needs_arm
def test_tables_shorter_than_the_bundles_vectors_fail_on_each_target(bundles, tmp_path):
    """The kit knows how much evidence it must see (``gpc_vectors.h``): one vector fewer
    than ``vectors.txt`` holds, every one of them right, is a failure on the chips too."""
    b = bundles["proposed"]
    short = common.head_vectors((b / "vectors.txt").read_text(), n_vectors(b) - 1)
    avr = avr_sim.run_avr(b, tmp_path / "avr", vectors=short)
    m4 = m4_qemu.run_cortex_m4(b, tmp_path / "m4", vectors=short)
    for res in (avr, m4["kit"]):
        assert not res["passed"] and res["mismatches"] == 0 and not res["table_ok"]
        assert res["vectors"] == res["expected"] - 1


def test_far_flash_vectors_keep_every_vector():
    text = "R\nV 1 2 3 4\nV -5 6 -7 8\nR\nV 9 10 11 12\n"
    c = avr_sim.avr_vectors(text)
    assert "gpc_kit_n_vectors = UINT32_C(3)" in c and "gpc_kit_n_segments = UINT32_C(2)" in c
    assert "{UINT32_C(0), UINT32_C(2)}" in c
    assert "{UINT32_C(4294967291), UINT32_C(6), UINT32_C(4294967289), UINT32_C(8)}" in c


@needs_frama_c
@pytest.mark.slow
@pytest.mark.parametrize("name,machdep", EVA_CASES)
def test_eva_proves_no_run_time_error(bundles, name, machdep):
    res = prove(bundles[name], machdep)
    assert res["alarms"] == 0 and res["coverage_pct"] == 100


def alarms_where_the_bundle_proves(bundle, planted: str, file: str = "gpc_ctrl.c") -> int:
    """EVA's alarms on ``planted`` (the text of the bundle's ``file``) at the precision
    that proves ``bundle``'s own step (a coarser one could raise alarms on the right code
    too)."""
    clean = prove(bundle, "x86_16")
    assert clean["alarms"] == 0
    res = prove(bundle, "x86_16", source=planted, precision=clean["precision"], planted_in=file)
    return res["alarms"]


@needs_frama_c
def test_eva_catches_a_single_precision_rate_left_unclamped(bundles):
    """The measured rate used without its clamp: the largest finite singles times the
    free response overflow to infinity, and EVA says so (non-finite values are alarms)."""
    src = (bundles["float32"] / "gpc_ctrl.c").read_text()
    clamp = "y = gpc_clamp(gpc_entry(rate_meas), -GPC_RATE_MAX, GPC_RATE_MAX);"
    planted = src.replace(clamp, "y = gpc_entry(rate_meas);")
    assert planted != src
    assert alarms_where_the_bundle_proves(bundles["float32"], planted) > 0


MUL32 = ("return acc + (a * b);", "return acc + ((int32_t)a * (int32_t)b);")
"""A multiply-accumulate done in 32 bits (planted)."""


@needs_frama_c
def test_eva_catches_a_multiply_done_in_32_bits(bundles):
    src = (bundles["proposed-p1"] / "gpc_arith.h").read_text()
    planted = src.replace(*MUL32)
    assert planted != src
    assert alarms_where_the_bundle_proves(bundles["proposed-p1"], planted, "gpc_arith.h") > 0


@needs_frama_c
def test_the_precision_climbs_only_while_there_are_alarms(bundles):
    """The bundle proves at the first rung; a planted bug is tried at every rung, and
    its alarms are the finest one's."""
    b = bundles["proposed-p1"]
    assert prove(b)["precision"] == PRECISIONS[0]
    arith = (b / "gpc_arith.h").read_text()
    planted = prove(b, source=arith.replace(*MUL32), planted_in="gpc_arith.h")
    assert planted["precision"] == PRECISIONS[-1] and planted["alarms"] > 0


@needs_frama_c
def test_eva_catches_a_multiplier_left_without_its_box(bundles):
    """The constrained step's multipliers unclipped: an iterate can leave 32 bits, and
    EVA says so."""
    src = (bundles["proposed-qp-p1"] / "gpc_ctrl.c").read_text()
    box = "return (int32_t)gpc_clamp(v, -(int64_t)gpc_qp_ubl[r], gpc_qp_ubh[r]);"
    planted = src.replace(box, "return (int32_t)v;")
    assert planted != src
    assert alarms_where_the_bundle_proves(bundles["proposed-qp-p1"], planted) > 0
