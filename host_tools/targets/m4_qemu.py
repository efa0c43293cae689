"""The bundle on a Cortex-M4 (M4F for the single-precision step) bare metal in QEMU.

The bundle's ``gpc_ctrl.c`` with its own test driver, and again with the kit (vectors
compiled in, ``targets/cortex_m4/port_m4.c``), built with ``arm-none-eabi-gcc`` and the
flags of every target, on QEMU's MPS2-AN386 with semihosting (a startup file and linker
script of gpcemu's, ``targets/cortex_m4/``); the driver reads ``vectors.txt`` through
semihosting; each one's exit code is QEMU's.
"""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

from gpcemu.handoff import kit
from gpcemu.handoff.codegen import is_single_precision
from gpcemu.targets.common import (
    CFLAGS,
    NO_LIBRARY_CALLS,
    TargetError,
    in_work,
    kit_result,
    port_files,
    run_tool,
)

FPU_FLAGS = ["-mfpu=fpv4-sp-d16", "-mfloat-abi=hard", "-DGPC_FPU_FTZ"]
"""The single-precision bundle on the Cortex-M4F: hardware single precision, and the
FPU's own flush to zero (set by ``targets/cortex_m4/startup.c``) in place of the step's."""
FLOAT_CFLAGS = ["-Wdouble-promotion", "-Wfloat-conversion", "-ffp-contract=off"]
FORBIDDEN_M4F = re.compile(r"^(vdiv|vsqrt|sdiv|udiv)(\.|$)|\.f64")
"""In the step's disassembly, a mnemonic that is a division (floating or integer), a
square root, or double precision. A call of a helper or of the library shows as an
undefined symbol of the object (``library_calls``); a call of the step's own functions
is not one."""


def object_check(obj: Path, work: Path) -> dict:
    """The step's object on the Cortex-M4F: every forbidden instruction
    (:data:`FORBIDDEN_M4F`) and the count of single-precision ones."""
    dis = run_tool(["arm-none-eabi-objdump", "-d", "--no-show-raw-insn", str(obj)], work).stdout
    mnemonics = [
        ln.split("\t")[1].strip()
        for ln in dis.splitlines()
        if re.match(r"\s+[0-9a-f]+:\t", ln) and len(ln.split("\t")) > 1
    ]
    return {
        "forbidden": sorted({m for m in mnemonics if FORBIDDEN_M4F.search(m)}),
        "single_precision_instructions": sum(1 for m in mnemonics if m.endswith(".f32")),
        "instructions": len(mnemonics),
    }


def _qemu_m4(w: Path, elf: str) -> subprocess.CompletedProcess:
    return run_tool(
        ["qemu-system-arm", "-M", "mps2-an386", "-nographic", "-monitor", "none"]
        + ["-serial", "none", "-semihosting-config", "enable=on,target=native", "-kernel", elf],
        w,
    )


def _link_m4(w: Path, cpu: list[str], inc: list[str], out: str, *inputs: str) -> None:
    run_tool(
        ["arm-none-eabi-gcc", *cpu, *CFLAGS, *inc, "--specs=rdimon.specs", "-nostartfiles"]
        + ["-T", "mps2.ld", "-o", out, *inputs],
        w,
    )


@in_work("gpcemu-m4-")
def run_cortex_m4(
    bundle: str | Path,
    work: str | Path | None = None,
    vectors: str | None = None,
    fpu_ftz: bool = True,
) -> dict:
    """Build and run, on the MPS2-AN386 Cortex-M4 in QEMU, the bundle's own driver (it
    reads ``vectors.txt`` by semihosting) and its kit (``f28335/gpc_kit.c``, the vectors
    compiled in, with gpcemu's M4 port): the single-precision bundle on its FPU,
    flush-to-zero set unless ``fpu_ftz`` is False (a planted fault); ``vectors`` replaces
    the vectors both replay, against the bundle's evidence (a planted corruption)."""
    b = Path(bundle).resolve()
    assert work is not None  # in_work made it a folder
    w = Path(work)
    text = vectors if vectors is not None else (b / "vectors.txt").read_text()
    (w / "vectors.txt").write_text(text)
    (w / "gpc_kit_vectors.c").write_text(kit.vectors_source(*kit.vector_words(text)))
    for name in ("startup.c", "mps2.ld", "port_m4.c"):
        shutil.copy(port_files("cortex_m4") / name, w / name)
    single = is_single_precision(b)
    cpu = ["-mcpu=cortex-m4", "-mthumb", "-O2", *NO_LIBRARY_CALLS]
    if single:
        cpu += [*FPU_FLAGS, *FLOAT_CFLAGS]
    inc = [f"-I{b}", f"-I{b / kit.KIT_DIR}"]
    run_tool(["arm-none-eabi-gcc", *cpu, *CFLAGS, *inc, "-c", str(b / "gpc_ctrl.c")], w)
    undefined = run_tool(["arm-none-eabi-nm", "-u", "gpc_ctrl.o"], w).stdout.split()
    obj = object_check(w / "gpc_ctrl.o", w) if single else None
    start = cpu if fpu_ftz else [f for f in cpu if f != "-DGPC_FPU_FTZ"]
    run_tool(["arm-none-eabi-gcc", *start, *CFLAGS, "-c", "startup.c", "-o", "startup.o"], w)
    run_tool(["arm-none-eabi-gcc", *start, *CFLAGS, "-DGPC_KIT", "-c", "startup.c"]
         + ["-o", "startup_kit.o"], w)  # fmt: skip
    _link_m4(w, cpu, inc, "gpc_test.elf", "startup.o", "gpc_ctrl.o", str(b / "gpc_test_driver.c"))
    kit_src = [str(b / kit.KIT_DIR / "gpc_kit.c"), "gpc_kit_vectors.c", "port_m4.c"]
    _link_m4(w, cpu, inc, "gpc_kit.elf", "startup_kit.o", "gpc_ctrl.o", *kit_src)
    r = _qemu_m4(w, "gpc_test.elf")
    m = re.search(r"PASS: (\d+) vectors", r.stdout)
    f = re.search(r"FAIL at vector (\d+)", r.stdout)
    if not m and not re.search(r"^FAIL", r.stdout, re.M):  # a mismatch, or the evidence
        raise TargetError(
            f"qemu-system-arm gave no verdict (exit {r.returncode}):\n{r.stdout}{r.stderr}"
        )
    target = "cortex-m4f-mps2-an386" if single else "cortex-m4-mps2-an386"
    k = _qemu_m4(w, "gpc_kit.elf")
    kit_res = kit_result(k.stdout + k.stderr, target) | {"exit_code": k.returncode}
    return {
        "target": target,
        "object": obj,
        "passed": r.returncode == 0 and bool(m) and kit_res["passed"] and k.returncode == 0,
        "exit_code": r.returncode,
        "vectors": int(m.group(1)) if m else 0,
        "mismatches": 0 if m else 1,
        "first_mismatch": int(f.group(1)) if f else None,
        "library_calls": undefined,
        "kit": kit_res,
    }
