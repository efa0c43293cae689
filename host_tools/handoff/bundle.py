"""The handoff bundle: generated C, the emulator's test vectors, a driver, a README.

``write_bundle(cfg, folder)`` writes everything through
:func:`gpcemu.output.folders.output_folder`: a failure or an interruption leaves the previous
bundle as it was. ``make -C folder test`` then builds the step with the engineer's own
compiler and replays the vectors.
"""

from __future__ import annotations

import os
import string

from gpcemu.core.config import Config
from gpcemu.handoff import kit, misra
from gpcemu.handoff.arithmetic import CDesign, c_design
from gpcemu.handoff.codegen import generate, template
from gpcemu.handoff.digest import vectors_header
from gpcemu.handoff.vectors import vector_text, vectors
from gpcemu.output.folders import output_folder

SCRATCH = ("gpc_test",)
"""What the bundle's own Makefile builds in it (its ``make clean`` removes them): gpcemu's
to replace with the bundle."""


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


def readme(cfg: Config, d: CDesign, n_vectors: int) -> str:
    """The bundle's README: ``templates/README.md`` with its arithmetic's parts
    (:func:`readme_parts`) and the design's fields."""
    c, qz = cfg.controller, d.qz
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
        misra=misra.markdown(d.arithmetic.deviations),
    )
    parts = readme_parts(d.arithmetic.name)
    parts = {k: string.Template(v).substitute(fields) for k, v in parts.items()}
    return string.Template(template("README.md")).substitute(fields | parts)


def files(cfg: Config) -> tuple[dict[str, str], int]:
    """The bundle's files of ``cfg``'s design in its arithmetic (``sim.controller =
    "float32"``: the single-precision step's; otherwise the Q-format step's) and its
    vector count."""
    d = c_design(cfg)
    segs = vectors(cfg, d)
    out = generate(d)
    n = sum(s[0].size for s in segs)
    out["vectors.txt"] = vector_text(segs, d)
    out["gpc_vectors.h"] = vectors_header(out["vectors.txt"])
    out["README.md"] = readme(cfg, d, n)
    out["misra_deviations.txt"] = misra.suppressions(out, d.arithmetic.deviations)
    out.update(kit.files(out["vectors.txt"], d.arithmetic.kit, n))
    return out, n


def write_bundle(cfg: Config, folder: str) -> dict:
    """Write the bundle as the folder ``folder`` (a previous one is replaced whole, or left
    as it was if this fails); returns a summary. ``sim.controller = "float32"``: the
    single-precision step's C; otherwise the Q-format step's."""
    out, n = files(cfg)
    with output_folder(folder, SCRATCH) as tmp:
        for name, text in out.items():
            os.makedirs(os.path.dirname(os.path.join(tmp, name)), exist_ok=True)
            with open(os.path.join(tmp, name), "w") as fh:
                fh.write(text)
    return {"folder": folder, "files": sorted(out), "vectors": n}
