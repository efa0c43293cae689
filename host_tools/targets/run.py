"""The C handoff run where it will run: an AVR ATmega2560 (16-bit ``int``) in simavr and
a Cortex-M4 bare metal in QEMU, the bundle's sources unmodified.

* **AVR**: the bundle's ``gpc_ctrl.c`` with the bundle's F28335 kit (``f28335/gpc_kit.c``,
  one harness source for every target) and gpcemu's AVR port (``targets/avr/port_avr.c``),
  built with ``avr-gcc -std=c99 -Wall -Wextra -Werror -pedantic -Wconversion -Os``. The
  bundle's vectors go into far flash (``gpc_kit_vectors.c``, written from ``vectors.txt``;
  the one file that needs GNU C, for its ``__memx`` address space); the kit checks every
  code and state digest and the tables' digest, and times every call with Timer 1 at the
  CPU clock (min, median, max).
* **Cortex-M4**: the bundle's ``gpc_ctrl.c`` with its own test driver, and again with the
  kit (vectors compiled in, ``targets/cortex_m4/port_m4.c``), built with
  ``arm-none-eabi-gcc`` and the same flags, on QEMU's MPS2-AN386 with semihosting (a
  startup file and linker script of gpcemu's, ``targets/cortex_m4/``); the driver reads
  ``vectors.txt`` through semihosting; each one's exit code is QEMU's.
* **Host**: the kit with the host's ``cc`` and ``targets/host/port_host.c``
  (:func:`run_host`), so every test run runs the kit's code.

``python -m gpcemu.targets.run`` (``make targets``) runs both for every preset
and for horizons 1 and 16, with the static proof of ``gpcemu.targets.prove``.
"""

from __future__ import annotations

import argparse
import functools
import re
import shutil
import subprocess
import sys
import tempfile
from importlib import resources
from pathlib import Path

import numpy as np

from gpcemu.core.config import resolve
from gpcemu.core.design.quantize import quantize
from gpcemu.core.design.quantize_qp import quantize_qp
from gpcemu.handoff import kit, misra
from gpcemu.handoff.bundle import write_bundle
from gpcemu.handoff.codegen import is_single_precision
from gpcemu.handoff.cycles import count_ops
from gpcemu.handoff.digest import vectors_header
from gpcemu.output.errors import ToolError
from gpcemu.output.workdir import work_folder
from gpcemu.targets.prove import prove

CFLAGS = ["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-Wconversion"]
AVR_TOOLS = ("avr-gcc", "simavr")
ARM_TOOLS = ("arm-none-eabi-gcc", "qemu-system-arm")
NO_LIBRARY_CALLS = ["-fno-tree-loop-distribute-patterns"]
"""GCC turns a loop that only zeroes an array (``gpc_init``'s of the constrained step's
multipliers) into a call of ``memset`` unless told not to; the step's own code calls
nothing, and the targets are built so that the object shows it."""
AVR_MCU_HEADER_DIR = "/usr/include/simavr/avr"  # avr_mcu_section.h (Debian libsimavr-dev)
VECTORS_PER_CHUNK = 2000  # 32000 bytes: under AVR's object size limit


class TargetError(ToolError):
    """A target tool failed (message has its command and output)."""


def missing(tools: tuple[str, ...]) -> list[str]:
    """The tools not on PATH (``make setup-tools`` installs them)."""
    out = [t for t in tools if shutil.which(t) is None]
    if tools is AVR_TOOLS and not Path(AVR_MCU_HEADER_DIR, "avr_mcu_section.h").exists():
        out.append("libsimavr-dev")
    return out


def in_work(prefix: str):
    """Decorate a run whose second argument is its ``work`` folder: the caller's (kept)
    or, when ``None``, a temporary folder named ``prefix...``, removed when the run
    ends (:func:`gpcemu.output.workdir.work_folder`)."""

    def decorate(run):
        @functools.wraps(run)
        def in_its_folder(bundle, work=None, *args, **kwargs):
            with work_folder(work, prefix) as w:
                return run(bundle, w, *args, **kwargs)

        return in_its_folder

    return decorate


def _files(kind: str) -> Path:
    return Path(str(resources.files("gpcemu.targets").joinpath(kind)))


def _run(cmd: list[str], cwd: Path, timeout: float = 900) -> subprocess.CompletedProcess:
    r = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, timeout=timeout)
    if r.returncode != 0 and cmd[0].endswith("cc"):  # a compiler: its message
        raise TargetError(f"{' '.join(cmd)}\n{r.stdout}{r.stderr}")
    return r


def head_vectors(text: str, n: int) -> str:
    """The bundle's vectors up to the n-th (with their resets).

    >>> head_vectors("# c\\nR\\nV 1 2 3 4\\nV 5 6 7 8\\nR\\nV 9 10 11 12\\n", 1)
    '# c\\nR\\nV 1 2 3 4\\n'
    """
    out, seen = [], 0
    for line in text.splitlines():
        if line.startswith("V"):
            if seen == n:
                break
            seen += 1
        out.append(line)
    return "\n".join(out) + "\n"


def avr_vectors(text: str) -> str:
    """The kit's ``gpc_kit_vectors.c`` for the AVR: the tables in far flash, in chunks
    (``__memx``: GNU C), behind the interface of the bundle's ``gpc_kit_vectors.h``."""
    resets, vecs = kit.vector_words(text)
    c = [
        "/* gpc_kit_vectors.c for the ATmega2560: the vectors in far flash (gpcemu). */",
        '#include "gpc_kit_vectors.h"',
        *kit.counts(resets, vecs),
    ]
    ch = VECTORS_PER_CHUNK
    n_ch = max(-(-len(vecs) // ch), 1)
    for k in range(n_ch):
        part = vecs[k * ch : (k + 1) * ch] or [(0, 0, 0, 0)]
        c.append(f"static const __memx struct gpc_kit_vec chunk{k}[{len(part)}] = {{")
        c += ["    {" + ", ".join(f"UINT32_C({w})" for w in v) + "}," for v in part]
        c.append("};")
    c += [
        "void gpc_kit_vector(uint32_t k, struct gpc_kit_vec *v)",
        "{",
        f"    uint16_t i = (uint16_t)(k % {ch}U);",
        f"    switch ((uint16_t)(k / {ch}U)) {{",
    ]
    c += [f"    case {k}u: *v = chunk{k}[i]; break;" for k in range(n_ch)]
    c += ["    default: *v = chunk0[0]; break;", "    }", "}", ""]
    return "\n".join(c)


AVR_KIT_SAMPLES = 512
"""The calls the AVR keeps for the kit's median (a word each: 2 KB of its 8 KB)."""


def _kit_evidence(b: Path, w: Path, first: int | None, vectors: str | None) -> str:
    """The vectors' text the kit's tables hold, and where their evidence is: the bundle's
    ``gpc_vectors.h``, or, for a deliberate ``first`` vectors, one written for them."""
    text = vectors if vectors is not None else (b / "vectors.txt").read_text()
    if first is not None:
        text = head_vectors(text, first)
        (w / "gpc_vectors.h").write_text(vectors_header(text))
    return text


def _kit_result(out: str, target: str) -> dict:
    """The kit's report (``f28335/gpc_kit.c``) as a dict."""
    m = re.search(
        r"GPC-KIT vectors (\d+) of (\d+), table (ok|differs), mismatches (\d+), "
        r"first (\d+) (code|state|-)",
        out,
    )
    cy = re.search(
        r"GPC-KIT cycles min (\d+) median (\d+) max (\d+) of (\d+) calls, sum (\d+), "
        r"overhead (\d+)",
        out,
    )
    verdict = re.search(r"GPC-KIT (PASS|FAIL)", out)
    if not (m and cy and verdict):
        raise TargetError(f"the kit gave no report on {target}:\n{out}")
    n, expected, table, bad, first, what = m.groups()
    lo, median, hi, of, total, ovh = (int(x) for x in cy.groups())
    return {
        "target": target,
        "passed": verdict.group(1) == "PASS",
        "vectors": int(n),
        "expected": int(expected),
        "table_ok": table == "ok",
        "mismatches": int(bad),
        "first_mismatch": int(first) or None,
        "what": None if what == "-" else what,
        "cycles": {
            "min": lo,
            "median": median,
            "max": hi,
            "mean": total / int(n) if int(n) else 0.0,
            "median_of": of,
            "calls": int(n),
            "overhead": ovh,
        },
    }


@in_work("gpcemu-kit-")
def run_host(
    bundle: str | Path,
    work: str | Path | None = None,
    vectors: str | None = None,
    first: int | None = None,
) -> dict:
    """The bundle's kit built with the host's ``cc`` and gpcemu's host port
    (``targets/host/port_host.c``) and run: ``vectors`` and ``first`` as for
    :func:`run_avr`. Spans in nanoseconds, not cycles."""
    b = Path(bundle).resolve()
    assert work is not None  # in_work made it a folder
    w = Path(work)
    text = _kit_evidence(b, w, first, vectors)
    (w / "gpc_kit_vectors.c").write_text(kit.vectors_source(*kit.vector_words(text)))
    shutil.copy(_files("host") / "port_host.c", w / "port_host.c")
    inc = [f"-I{w}", f"-I{b}", f"-I{b / kit.KIT_DIR}"]
    srcs = [str(b / "gpc_ctrl.c"), str(b / kit.KIT_DIR / "gpc_kit.c"), "gpc_kit_vectors.c"]
    _run(
        ["cc", *CFLAGS, "-O2", "-ffp-contract=off", *inc, "-o", "gpc_kit", *srcs, "port_host.c"], w
    )
    r = subprocess.run([str(w / "gpc_kit")], cwd=w, capture_output=True, text=True, timeout=300)
    return _kit_result(r.stdout + r.stderr, "host") | {"exit_code": r.returncode}


@in_work("gpcemu-avr-")
def run_avr(
    bundle: str | Path,
    work: str | Path | None = None,
    vectors: str | None = None,
    first: int | None = None,
) -> dict:
    """The bundle's kit (``f28335/gpc_kit.c``) on the ATmega2560 in simavr, with
    gpcemu's AVR port: every vector, or the ``first`` ones (their evidence then written
    for them); ``vectors`` replaces the text the tables hold, against the bundle's
    evidence (a planted corruption or truncation)."""
    b = Path(bundle).resolve()
    assert work is not None  # in_work made it a folder
    w = Path(work)
    (w / "gpc_kit_vectors.c").write_text(avr_vectors(_kit_evidence(b, w, first, vectors)))
    for name in ("port_avr.c", "avr_console.h"):
        shutil.copy(_files("avr") / name, w / name)
    mcu = ["-mmcu=atmega2560", "-DF_CPU=16000000UL", "-Os", *NO_LIBRARY_CALLS]
    mcu.append(f"-DGPC_KIT_SAMPLES={AVR_KIT_SAMPLES}u")
    inc = [f"-I{w}", f"-I{b}", f"-I{b / kit.KIT_DIR}", f"-I{AVR_MCU_HEADER_DIR}"]
    for src, std in (
        (b / "gpc_ctrl.c", "-std=c99"),
        (b / kit.KIT_DIR / "gpc_kit.c", "-std=c99"),
        (w / "port_avr.c", "-std=c99"),
        (w / "gpc_kit_vectors.c", "-std=gnu99"),
    ):
        flags = [f if f != "-std=c99" else std for f in CFLAGS]
        _run(["avr-gcc", *mcu, *flags, *inc, "-c", str(src), "-o", f"{src.stem}.o"], w)
    objs = ["gpc_kit.o", "gpc_ctrl.o", "port_avr.o", "gpc_kit_vectors.o"]
    _run(
        ["avr-gcc", "-mmcu=atmega2560", "-Wl,--section-start=.mmcu=0x910000"]
        + ["-o", "kit.elf", *objs],
        w,
    )
    r = _run(["simavr", "kit.elf"], w)
    return _kit_result(r.stdout + r.stderr, "avr-atmega2560")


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
    dis = _run(["arm-none-eabi-objdump", "-d", "--no-show-raw-insn", str(obj)], work).stdout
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
    return _run(
        ["qemu-system-arm", "-M", "mps2-an386", "-nographic", "-monitor", "none"]
        + ["-serial", "none", "-semihosting-config", "enable=on,target=native", "-kernel", elf],
        w,
    )


def _link_m4(w: Path, cpu: list[str], inc: list[str], out: str, *inputs: str) -> None:
    _run(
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
        shutil.copy(_files("cortex_m4") / name, w / name)
    single = is_single_precision(b)
    cpu = ["-mcpu=cortex-m4", "-mthumb", "-O2", *NO_LIBRARY_CALLS]
    if single:
        cpu += [*FPU_FLAGS, *FLOAT_CFLAGS]
    inc = [f"-I{b}", f"-I{b / kit.KIT_DIR}"]
    _run(["arm-none-eabi-gcc", *cpu, *CFLAGS, *inc, "-c", str(b / "gpc_ctrl.c")], w)
    undefined = _run(["arm-none-eabi-nm", "-u", "gpc_ctrl.o"], w).stdout.split()
    obj = object_check(w / "gpc_ctrl.o", w) if single else None
    start = cpu if fpu_ftz else [f for f in cpu if f != "-DGPC_FPU_FTZ"]
    _run(["arm-none-eabi-gcc", *start, *CFLAGS, "-c", "startup.c", "-o", "startup.o"], w)
    _run(["arm-none-eabi-gcc", *start, *CFLAGS, "-DGPC_KIT", "-c", "startup.c"]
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
    kit_res = _kit_result(k.stdout + k.stderr, target) | {"exit_code": k.returncode}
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


BUNDLES = {
    "conventional": ("conventional", []),
    "eps1.7": ("eps1.7", []),
    "proposed": ("proposed", []),
    "proposed-p1": ("proposed", ["controller.p=1"]),
    "proposed-p16": ("proposed", ["controller.p=16"]),
    "proposed-qp": ("proposed", ["controller.constraints=qp", "controller.envelope=step"]),
    "float32": ("proposed", ["sim.controller=float32"]),
    "float32-p16": ("proposed", ["sim.controller=float32", "controller.p=16"]),
    "float32-qp": (
        "proposed",
        ["sim.controller=float32", "controller.constraints=qp", "controller.envelope=step"],
    ),
}
"""The bundles ``make targets`` runs: every preset, horizons 1 and 16, the constrained
step with the envelope, and the single-precision step (on the Cortex-M4F only: the AVR
has no FPU)."""


def main(argv: list[str] | None = None) -> int:
    """``make targets``: every bundle on both targets, and the EVA proof
    (``--bundle NAME``, repeatable: only those)."""
    parser = argparse.ArgumentParser(prog="make targets", description=main.__doc__)
    parser.add_argument("--bundle", action="append", choices=list(BUNDLES), default=[])
    args = parser.parse_args(argv)
    chosen = {k: v for k, v in BUNDLES.items() if not args.bundle or k in args.bundle}
    gaps = missing(AVR_TOOLS) + missing(ARM_TOOLS) + missing(("cppcheck",))
    if gaps:
        print(f"make targets: missing {', '.join(gaps)} (make setup-tools installs them)")
        return 2
    bad = 0
    with tempfile.TemporaryDirectory(prefix="gpcemu-targets-") as tmp:
        for name, (preset, sets) in chosen.items():
            d = Path(tmp) / name
            cfg = resolve(preset, overrides=sets)
            write_bundle(cfg, str(d))
            runs = (run_cortex_m4,) if is_single_precision(d) else (run_avr, run_cortex_m4)
            for run in runs:
                res = run(d, Path(tmp) / f"{name}-{run.__name__}")
                obj = res.get("object")
                bad += 0 if res["passed"] and not (obj and obj["forbidden"]) else 1
                cyc = res.get("cycles")
                extra = (
                    f" by the kit, cycles a call min {cyc['min']} median {cyc['median']} "
                    f"max {cyc['max']} (mean {cyc['mean']:.0f})"
                    if cyc
                    else f", library calls: {res['library_calls'] or 'none'}"
                )
                if "kit" in res:
                    extra += (
                        f"; the kit: {res['kit']['vectors']} vectors, "
                        f"{res['kit']['mismatches']} mismatches, "
                        + ("passed" if res["kit"]["passed"] else "FAILED")
                    )
                if obj:
                    extra += (
                        f"; the step's object: {obj['single_precision_instructions']} of "
                        f"{obj['instructions']} instructions single precision, division "
                        f"or double: {', '.join(obj['forbidden']) or 'none'}"
                    )
                print(
                    f"{res['target']:<22} {name:<14} {res['vectors']} vectors compared, "
                    f"{res['mismatches']} mismatches{extra}",
                    flush=True,
                )
                if cyc:
                    z = np.zeros(4, np.int32)
                    qz = quantize(cfg)
                    qq = quantize_qp(cfg, qz) if cfg.controller.constraints == "qp" else None
                    chk = avr_cycle_check(d, count_ops(qz, z, z, qq), cyc)
                    print(
                        f"{'avr cycle model':<22} {name:<14} predicted "
                        f"{chk['predicted']:.0f}, measured {chk['measured_mean']:.0f} "
                        f"cycles (predicted/measured {chk['ratio']:.3f})",
                        flush=True,
                    )
            for machdep in ("x86_16", "x86_64"):
                pr = prove(d, machdep)
                bad += 0 if pr["alarms"] == 0 else 1
                print(
                    f"{'frama-c eva ' + machdep:<22} {name:<14} {pr['alarms']} alarms "
                    f"({pr['verdict']}, precision {pr['precision']}, {pr['seconds']:.0f} s)",
                    flush=True,
                )
            found, beyond = misra.findings(d), misra.findings(d, suppress=True)
            bad += 0 if not beyond else 1
            print(
                f"{'misra c:2012 cppcheck':<22} {name:<14} {len(beyond)} findings beyond "
                f"the {len(found)} documented deviation lines "
                f"(rules {', '.join(sorted({r for r, _, _ in found}))})",
                flush=True,
            )
    print(
        "make targets: "
        + ("all bit-exact, no alarm, MISRA as documented" if bad == 0 else f"{bad} failures")
    )
    return 0 if bad == 0 else 1


AVR_BRANCH_CYCLES = 5
"""A loop iteration or test on the AVR: a taken BRNE (2 cycles) and the CP/CPC compare of
a 16-bit counter with its increment (3), from the AVR instruction set's cycle counts."""


@in_work("gpcemu-avrcal-")
def avr_op_costs(bundle: str | Path, work: str | Path | None = None) -> dict[str, dict]:
    """The AVR cost of each operation class of the bundle's step, measured in simavr by
    ``targets/avr/calib.c`` on the bundle's own primitives (built as the step is built),
    with the instruction set's figure for a branch; each with its source."""
    b = Path(bundle).resolve()
    assert work is not None  # in_work made it a folder
    w = Path(work)
    for name in ("calib.c", "avr_console.h"):
        shutil.copy(_files("avr") / name, w / name)
    _run(
        [
            "avr-gcc",
            "-mmcu=atmega2560",
            "-DF_CPU=16000000UL",
            "-Os",
            *CFLAGS,
            f"-I{b}",
            f"-I{AVR_MCU_HEADER_DIR}",
            "-Wl,--section-start=.mmcu=0x910000",
            "-o",
            "calib.elf",
            "calib.c",
        ],
        w,
    )
    r = _run(["simavr", "calib.elf"], w)
    out = {}
    for name, total, n in re.findall(r"COST (\w+) (\d+) (\d+)", r.stdout + r.stderr):
        out[name] = {
            "cycles": int(total) / int(n),
            "source": "measured in simavr: the bundle's "
            "own primitive, as the step uses it (targets/avr/calib.c)",
        }
    if len(out) != 7:
        raise TargetError(f"the AVR calibration gave {sorted(out)}")
    out["branch"] = {
        "cycles": AVR_BRANCH_CYCLES,
        "source": "AVR instruction set: taken BRNE 2 cycles, CP/CPC and the counter's increment 3",
    }
    return out


def avr_cycle_check(bundle: str | Path, counts: dict[str, float], measured: dict) -> dict:
    """Predicted cycles of one call (the instrumented build's operation counts times the
    AVR cost model) against the cycles simavr measured; ``ratio`` = predicted/measured."""
    costs = avr_op_costs(bundle)
    predicted = sum(counts[k] * costs[k]["cycles"] for k in counts)
    return {
        "predicted": predicted,
        "measured_mean": measured["mean"],
        "measured_median": measured["median"],
        "measured_min": measured["min"],
        "measured_max": measured["max"],
        "ratio": predicted / measured["mean"],
        "cost_model": costs,
    }


if __name__ == "__main__":
    sys.exit(main())
