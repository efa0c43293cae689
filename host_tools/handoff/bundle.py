"""The handoff bundle: generated C, the emulator's test vectors, a driver, a README.

``write_bundle(cfg, folder)`` writes everything through
:func:`gpcemu.output.folders.output_folder`: a failure or an interruption leaves the previous
bundle as it was. ``make -C folder test`` then builds the step with the engineer's own
compiler and replays the vectors.
"""

from __future__ import annotations

import os
import string

import numpy as np

from gpcemu.core import build
from gpcemu.core.config import Config, resolve
from gpcemu.core.design.quantize import Quantized, quantize
from gpcemu.core.design.quantize_qp import QuantizedQp, quantize_qp
from gpcemu.core.simulate import simulate
from gpcemu.handoff import kit, misra
from gpcemu.handoff.bundle_f32 import (
    TINY_CALLS,
    TINY_SEGMENTS,
    limit_inputs_f32,
    segment_vectors_f32,
    tiny_segments,
    vector_text_f32,
)
from gpcemu.handoff.codegen import generate, template
from gpcemu.handoff.codegen_f32 import generate_f32
from gpcemu.handoff.digest import state_digests, vectors_header
from gpcemu.handoff.replay import states_from_reset
from gpcemu.output.folders import output_folder
from gpcemu_firmware import layout as L

VECTOR_SCENARIOS = {"step": 0.3, "square": 4.0, "rocking": 2.0}
LIMIT_VECTORS = 3000


SCRATCH = ("gpc_test",)
"""What the bundle's own Makefile builds in it (its ``make clean`` removes them): gpcemu's
to replace with the bundle."""


def limit_inputs(n: int, qz: Quantized, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Inputs at and around the range limits: int32 extremes, the full scale, zero,
    and servo-sized values, in random order."""
    rng = np.random.default_rng(seed)
    ymax = int(qz.prm[L.PRM_RATE_MAX])
    pool = np.array(
        [-(2**31), 2**31 - 1, ymax, -ymax, ymax + 1, -ymax - 1, 0, 1, -1], dtype=np.int64
    )
    pick = rng.integers(0, 3, size=(2, n))
    out = []
    for row in pick:
        v = np.where(
            row == 0,
            rng.choice(pool, n),
            np.where(
                row == 1, rng.integers(-(2**31), 2**31, n), rng.normal(0, 5 * 2.0**qz.qy, n).round()
            ),
        )
        out.append(np.clip(v, -(2**31), 2**31 - 1).astype(np.int32))
    return out[0], out[1]


def vectors(
    cfg: Config, qz: Quantized, qq: QuantizedQp | None = None
) -> list[tuple[np.ndarray, ...]]:
    """Segments of (rate_meas, rate_ref, expected code, digest of the state after the
    call), each from a reset state: the emulated closed loop of every scenario, then
    inputs at the range limits."""
    segs = [
        (qz.rate_to_q(run.rate_meas_dps), qz.rate_to_q(run.rate_ref_dps))
        for run in scenario_runs(cfg, "fixed")
    ]
    segs.append(limit_inputs(LIMIT_VECTORS, qz, seed=7))
    out = []
    qp_p = qq.design.p if qq is not None else 0
    for meas, ref in segs:
        code, states = states_from_reset(qz.prm, qq.prm if qq is not None else None, meas, ref)
        out.append((meas, ref, code, state_digests(states, qz.prm, qp_p)))
    return out


def vectors_f32(cfg: Config, prm32: np.ndarray, qp32: np.ndarray | None = None) -> list:
    """:func:`vectors` for the single-precision step: the closed loops under the float32
    firmware, then finite inputs at the limits of single precision, then short runs on
    tiny inputs (``gpcemu.handoff.bundle_f32``)."""
    segs = [
        (run.rate_meas_dps.astype(np.float32), run.rate_ref_dps.astype(np.float32))
        for run in scenario_runs(cfg, "float32")
    ]
    segs.append(limit_inputs_f32(LIMIT_VECTORS, float(prm32[L.PRM_RATE_MAX]), seed=7))
    segs += tiny_segments(TINY_SEGMENTS, TINY_CALLS, seed=8)
    return segment_vectors_f32(segs, prm32, qp32)


def scenario_runs(cfg: Config, controller: str) -> list:
    """The emulated closed loop of each of :data:`VECTOR_SCENARIOS` under ``controller``,
    the rest of ``cfg`` as it is."""
    flat = {f"{sec}.{k}": v for sec, vals in cfg.to_dict().items() for k, v in vals.items()}
    return [
        simulate(
            resolve(
                flags={
                    **flat,
                    "scenario.name": name,
                    "scenario.duration_s": dur,
                    "sim.controller": controller,
                }
            )
        )
        for name, dur in VECTOR_SCENARIOS.items()
    ]


def vector_text(segs) -> str:
    lines = [
        "# gpcemu test vectors: R = reset; V rate_meas rate_ref expected_code "
        "state_digest (gpc_digest.h)"
    ]
    for meas, ref, code, dig in segs:
        lines.append("R")
        lines += [
            f"V {a} {b} {c} {d}"
            for a, b, c, d in zip(meas.tolist(), ref.tolist(), code.tolist(), dig.tolist())
        ]
    return "\n".join(lines) + "\n"


def readme_parts(arithmetic: str) -> dict[str, str]:
    """The parts of the bundle's README that are its arithmetic's
    (``templates/readme/<arithmetic>.md``: blocks headed ``@@ name``), each still a
    template of the design's fields."""
    parts: dict[str, list[str]] = {}
    key = None
    for line in template(f"readme/{arithmetic}.md").splitlines():
        if line.startswith("@@ "):
            key = line[3:].strip()
            parts[key] = []
        elif key is not None:
            parts[key].append(line)
    return {k: "\n".join(v) for k, v in parts.items()}


def readme(
    cfg: Config,
    qz: Quantized | None,
    n_vectors: int,
    arithmetic: str = "fixed",
    deviations: tuple = misra.DEVIATIONS,
) -> str:
    """The bundle's README: ``templates/README.md`` with its arithmetic's parts
    (:func:`readme_parts`) and the design's fields."""
    c = cfg.controller
    fields = dict(
        correction=c.correction,
        p=c.p,
        alpha=c.alpha,
        lam=f"{c.lam:g}",
        q_slope=c.q_slope,
        eps_slope=c.eps_slope,
        rate_q=qz.qy if qz else "",
        row_q=qz.qe if qz else "",
        code_q=qz.qu if qz else "",
        rate_fullscale=f"{cfg.firmware.rate_fullscale_dps:g}",
        code_max=round(c.u_max_v / c.volts_per_code),
        u_max_v=f"{c.u_max_v:g}",
        volts_per_code=f"{c.volts_per_code:g}",
        n_vectors=n_vectors,
        misra=misra.markdown(deviations),
    )
    parts = {k: string.Template(v).substitute(fields) for k, v in readme_parts(arithmetic).items()}
    return string.Template(template("README.md")).substitute(fields | parts)


def files_f32(cfg: Config) -> tuple[dict[str, str], int]:
    """The single-precision bundle's files (``sim.controller = "float32"``) and its
    vector count."""
    ctrl = build.controller(cfg)
    prm32, qp32 = ctrl.prm, ctrl.qp
    segs = vectors_f32(cfg, prm32, qp32)
    files = generate_f32(prm32, qp32)
    n = sum(s[0].size for s in segs)
    files["vectors.txt"] = vector_text_f32(segs)
    files["gpc_vectors.h"] = vectors_header(files["vectors.txt"])
    files["README.md"] = readme(cfg, None, n, "float32", misra.DEVIATIONS_F32)
    files["misra_deviations.txt"] = misra.suppressions(files, misra.DEVIATIONS_F32)
    files.update(kit.files(files["vectors.txt"], kit.ARITHMETICS["float32"], n))
    return files, n


def write_bundle(cfg: Config, folder: str) -> dict:
    """Write the bundle as the folder ``folder`` (a previous one is replaced whole, or left
    as it was if this fails); returns a summary. ``sim.controller = "float32"``: the
    single-precision step's C; otherwise the Q-format step's."""
    if cfg.sim.controller == "float32":
        files, n = files_f32(cfg)
    else:
        qz = quantize(cfg)
        qq = quantize_qp(cfg, qz) if cfg.controller.constraints == "qp" else None
        segs = vectors(cfg, qz, qq)
        files = generate(qz, qq)
        n = sum(s[0].size for s in segs)
        files["vectors.txt"] = vector_text(segs)
        files["gpc_vectors.h"] = vectors_header(files["vectors.txt"])
        files["README.md"] = readme(cfg, qz, n)
        files["misra_deviations.txt"] = misra.suppressions(files)
        files.update(kit.files(files["vectors.txt"], kit.ARITHMETICS["fixed"], n))
    with output_folder(folder, SCRATCH) as tmp:
        for name, text in files.items():
            os.makedirs(os.path.dirname(os.path.join(tmp, name)), exist_ok=True)
            with open(os.path.join(tmp, name), "w") as fh:
                fh.write(text)
    return {"folder": folder, "files": sorted(files), "vectors": n}
