"""Cached kernels are dropped when any source they may inline has changed."""

from __future__ import annotations

from firmware.kernel_cache import guard


def test_a_changed_dependency_drops_the_cached_kernels(tmp_path):
    pkg, dep = tmp_path / "loops", tmp_path / "layouts"
    for d in (pkg, dep):
        (d / "__pycache__").mkdir(parents=True)
    (pkg / "loop.py").write_text("X = 1\n")
    (dep / "layout.py").write_text("OFFSET = 3\n")
    kernel = pkg / "__pycache__" / "loop.run-1.py311.nbi"
    guard(pkg, [dep])  # first sight: stamped
    kernel.write_text("cached")
    guard(pkg, [dep])  # nothing changed: kept
    assert kernel.exists()
    (dep / "layout.py").write_text("OFFSET = 4\n")
    guard(pkg, [dep])
    assert not kernel.exists()
    kernel.write_text("cached again")
    guard(pkg, [dep])
    assert kernel.exists()
