"""One jit policy: every compiled function of the firmware, the emulator and the host
tools takes its Numba options from :mod:`gpcemu_firmware.jit` (no ``njit`` spelt anywhere else,
no fast-math anywhere), read from the sources."""

from __future__ import annotations

import re

import pytest

from gpcemu_firmware import jit
from gpcemu_testing import ROOT

PACKAGES = ("firmware", "emulator", "host_tools")


def _sources():
    for pkg in PACKAGES:
        for f in sorted((ROOT / pkg).rglob("*.py")):
            if "__pycache__" not in f.parts and f.name != "jit.py":
                yield f


def test_no_kernel_spells_its_own_options():
    bad = [
        f"{f.relative_to(ROOT)}:{i}"
        for f in _sources()
        for i, line in enumerate(f.read_text().splitlines(), 1)
        if re.search(r"\bnjit\b|\bnumba\.jit\b|fastmath|cache=True", line)
    ]
    assert bad == []
    users = [f for f in _sources() if "from gpcemu_firmware.jit import" in f.read_text()]
    assert len(users) >= 15  # the kernels are there, and they use the policy


def test_the_policy_refuses_fast_math():
    with pytest.raises(ValueError, match="fast-math"):
        jit.kernel(fastmath=True)
    assert jit.OPTIONS == {"cache": True, "nogil": True, "fastmath": False, "error_model": "python"}
