"""Write the FPGA bundle: the generated files into a fresh folder beside the target,
moved into place when complete."""

from __future__ import annotations

import os
import string

from emulator.pwm import LOAD_MODES, MODULATIONS
from host_tools.config import Config
from host_tools.fpga.hdl import block_params, generate, template
from host_tools.outputs import output_folder

SCRATCH = (
    "sim_build",
    "results.xml",
    "cosim_result.json",
    "rtl.vcd",
    "__pycache__",
    "tb_vectors.vvp",
    "obj_dir",
)
"""What the bundle's own Makefile builds in it (its ``make clean`` removes them): gpcemu's
to replace with the bundle."""


def readme(bp: dict, periods: int) -> str:
    """The bundle's README, from ``templates/README.md``."""
    zp = bp["load"] == LOAD_MODES.index("zero_period")
    return string.Template(template("README.md")).substitute(
        carrier_khz=f"{bp['carrier_hz'] / 1e3:g}",
        clock_mhz=f"{bp['clock_hz'] / 1e6:g}",
        tbprd=bp["tbprd"],
        modulation=MODULATIONS[bp["modulation"]],
        load=LOAD_MODES[bp["load"]],
        db=bp["dead_band_ticks"],
        vpc=f"{bp['volts_per_code']:g}",
        bus=f"{bp['bus_v']:g}",
        gain=bp["gain"],
        shift=bp["shift"],
        offset=bp["offset"],
        exact="exact" if bp["exact"] else f"within {bp['worst_ticks']} tick of the rational ideal",
        zp_text=" and at counter = TBPRD" if zp else "",
        periods=periods,
    )


def write_bundle(cfg: Config, folder: str, periods: int, seed: int) -> dict:
    """Write the bundle into ``folder``; a failure leaves the previous one untouched."""
    files = generate(cfg, periods, seed)
    files["README.md"] = readme(block_params(cfg), periods)
    with output_folder(folder, SCRATCH) as tmp:
        for name, text in files.items():
            with open(os.path.join(tmp, name), "w") as fh:
                fh.write(text)
    return {"folder": folder, "files": sorted(files)}
