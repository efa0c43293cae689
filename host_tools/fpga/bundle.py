"""Write the FPGA bundle: the generated files into a fresh folder beside the target,
moved into place when complete."""

from __future__ import annotations

import os
import string

from gpcemu.core.config import Config
from gpcemu.core.key_spec import is_int
from gpcemu.core.schema import SEED_MAX
from gpcemu.fpga.hdl import block_params, generate, template
from gpcemu.fpga.limits import PERIODS_MAX, PERIODS_MIN
from gpcemu.output.errors import ConfigError
from gpcemu.output.folders import output_folder
from gpcemu_emulator.names import LOAD_MODES, MODULATIONS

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


"""The carrier periods a bundle's co-simulation runs (``--periods``)."""
TICKS_MAX = 2**31 - 1
"""The most clock ticks the testbench counts (a Verilog ``integer`` is 32 bits)."""
MAKE_UNSAFE = set(" \t\n$#:;'\"\\")
"""Characters of a path that the bundle's tools cannot build in (make splits words on
white space; Verilator's generated makefile holds the absolute path)."""


def check_request(cfg: Config, folder: str, periods, seed) -> None:
    """Refuse, before any work, what the bundle cannot be made of: ``periods`` outside
    its range or beyond the testbench's 32-bit tick count at this carrier, a ``seed``
    that is not a non-negative integer, a folder whose path the tools cannot build in."""
    if not is_int(periods) or not PERIODS_MIN <= periods <= PERIODS_MAX:
        raise ConfigError(f"--periods {periods!r} (allowed: {PERIODS_MIN} to {PERIODS_MAX})")
    ticks = int(periods) * 2 * block_params(cfg)["tbprd"]
    if ticks > TICKS_MAX:
        raise ConfigError(
            f"--periods {periods}: {ticks} clock ticks at this carrier (allowed: at most "
            f"{TICKS_MAX}, the testbench's 32-bit tick count)"
        )
    if not is_int(seed) or not 0 <= seed <= SEED_MAX:
        raise ConfigError(f"--seed {seed!r} (allowed: an integer from 0 to {SEED_MAX})")
    bad = sorted(MAKE_UNSAFE & set(os.path.realpath(folder)))
    if bad:
        raise ConfigError(
            f"--out '{folder}': its path holds {', '.join(repr(c) for c in bad)}, which make "
            f"and Verilator cannot build in (allowed: a path without white space or $#:;'\"\\)"
        )


def write_bundle(cfg: Config, folder: str, periods: int, seed: int) -> dict:
    """Write the bundle into ``folder``; a failure leaves the previous one untouched."""
    check_request(cfg, folder, periods, seed)
    files = generate(cfg, periods, seed)
    files["README.md"] = readme(block_params(cfg), periods)
    with output_folder(folder, SCRATCH) as tmp:
        for name, text in files.items():
            with open(os.path.join(tmp, name), "w") as fh:
                fh.write(text)
    return {"folder": folder, "files": sorted(files)}
