"""The target harnesses are where the runs read them (no toolchain needed)."""

from __future__ import annotations


def test_every_harness_source_the_runs_read_is_there():
    """Without a toolchain: the folders the target runs and the proof read their harness
    sources from (package data of ``gpcemu.targets``) hold them."""
    from importlib import resources

    from gpcemu.targets.common import port_files

    for kind, names in {
        "avr": ("port_avr.c", "calib.c", "avr_console.h"),
        "cortex_m4": ("startup.c", "mps2.ld", "port_m4.c"),
        "host": ("port_host.c",),
    }.items():
        for name in names:
            assert (port_files(kind) / name).is_file(), (kind, name)
    for name in ("eva_main.c", "eva_main_f32.c"):
        assert resources.files("gpcemu.targets").joinpath("eva", name).is_file(), name
