"""What gpcemu builds for itself leaves nothing in the system's temporary folder.

The tools that build or run in a folder of their own (the SIL library of each arithmetic,
a bundle's kit on the host, the scripts' worktrees) make it under ``tempfile``'s folder,
pointed here at an empty one: afterwards it is empty again, whether the work succeeded or
failed; a folder the caller names is kept.
"""

from __future__ import annotations

import shutil
import tempfile

import pytest

from gpcemu.targets import common as targets
from gpcemu_testing import run_cli


@pytest.fixture
def system_tmp(tmp_path, monkeypatch):
    """``tempfile``'s folder for this test: an empty one of its own."""
    d = tmp_path / "system-tmp"
    d.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(d))
    return d


@pytest.mark.parametrize("controller", ["fixed", "float32"])
def test_gpcemu_sil_leaves_no_folder_behind(system_tmp, controller):
    r = run_cli("sil", "--controller", controller, "--steps", "1000")
    assert r.returncode == 0, r.stderr
    assert list(system_tmp.iterdir()) == []


def test_the_kit_on_the_host_leaves_no_folder_behind_and_keeps_a_named_one(
    system_tmp, tmp_path, c_bundle
):
    bundle = c_bundle("fixed")
    assert targets.run_host(bundle, first=50)["passed"]
    assert list(system_tmp.iterdir()) == []
    kept = tmp_path / "kept"
    assert targets.run_host(bundle, kept, first=50)["passed"]
    assert (kept / "gpc_kit").is_file()


def test_a_failed_build_leaves_no_folder_behind(system_tmp, tmp_path, c_bundle):
    broken = tmp_path / "broken"
    shutil.copytree(c_bundle("fixed"), broken)
    (broken / "gpc_ctrl.c").write_text("this is not C\n")
    with pytest.raises(targets.TargetError):
        targets.run_host(broken, first=50)
    assert list(system_tmp.iterdir()) == []
