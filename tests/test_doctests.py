"""The examples in the docstrings run, module by module, under the import names a user
has (``gpcemu``, ``gpcemu_emulator``, ``gpcemu_firmware``): every module of the three
packages is imported once, by its own name, and its examples run as ``doctest`` runs them.
A module is found by walking the packages, so a new module's examples run without a new
line here; the count of examples is checked, so a walk that found fewer runs none
silently."""

from __future__ import annotations

import doctest
import importlib
import pkgutil
import tempfile

import pytest

import gpcemu
import gpcemu_emulator
import gpcemu_firmware

PACKAGES = (gpcemu_firmware, gpcemu_emulator, gpcemu)


def _modules() -> list[str]:
    names = []
    for pkg in PACKAGES:
        names.append(pkg.__name__)
        for info in pkgutil.walk_packages(pkg.__path__, pkg.__name__ + "."):
            if ".templates" not in info.name and not info.name.endswith("__main__"):
                names.append(info.name)
    return sorted(names)


MODULES = _modules()
WITH_EXAMPLES_MIN = 39
"""Modules with examples when this was written: a walk that finds fewer lost some."""


def _tests(name: str) -> list[doctest.DocTest]:
    module = importlib.import_module(name)
    finder = doctest.DocTestFinder(exclude_empty=True)
    return [t for t in finder.find(module, name) if t.examples]


WITH_EXAMPLES = [m for m in MODULES if _tests(m)]


def test_the_walk_finds_the_examples():
    assert len(WITH_EXAMPLES) >= WITH_EXAMPLES_MIN, WITH_EXAMPLES


@pytest.mark.parametrize("name", WITH_EXAMPLES)
def test_the_examples_run(name, tmp_path, monkeypatch):
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))  # the examples' folders: here
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS)
    for test in _tests(name):
        runner.run(test)
    result = runner.summarize(verbose=False)
    assert result.failed == 0, f"{result.failed} of {result.attempted} examples failed in {name}"
