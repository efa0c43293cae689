"""What gpcemu wrote in a folder: its manifest, and the entries it does not vouch for.

Every folder gpcemu writes carries :data:`MANIFEST`, which fingerprints each file it
wrote (size and SHA-256; a link's target; an empty folder). :func:`foreign_entries` is
the ownership test :mod:`gpcemu.output.folders` judges a target by: the entries the
manifest does not list, or lists otherwise than they are now.
"""

from __future__ import annotations

import hashlib
import json
import os
import stat
from collections.abc import Iterable
from pathlib import Path

from gpcemu.version import version

MANIFEST = ".gpcemu-manifest.json"
"""The marker inside every folder gpcemu writes: ``{"gpcemu": version, "command": ...,
"files": {relative path: {"size": bytes, "sha256": hex}}}`` (a manifest of an earlier
version lists the paths alone; those are judged by name)."""
_command = ["gpcemu"]


def set_command(argv: list[str]) -> None:
    """The command line the manifests record (the CLI sets it)."""
    _command[:] = ["gpcemu", *argv]


def _files(folder: Path) -> list[str]:
    """Every file and link under ``folder``, as sorted relative paths (an empty folder
    counts as an entry of its own)."""
    out = []
    for root, dirs, names in os.walk(folder):
        rel = Path(root).relative_to(folder)
        out += [str(rel / n) for n in names]
        out += [str(rel / d) + "/" for d in dirs if os.path.islink(os.path.join(root, d))]
        if not dirs and not names and root != str(folder):
            out.append(str(rel) + "/")
    return sorted(out)


def _fingerprint(path: Path) -> dict | None:
    """What an entry is: a regular file's size and SHA-256, a link's target, an empty
    folder (None: anything else, a FIFO or a device)."""
    p = str(path).rstrip("/")
    st = os.lstat(p)
    if stat.S_ISLNK(st.st_mode):
        return {"link": os.readlink(p)}
    if stat.S_ISDIR(st.st_mode):
        return {"folder": True}
    if not stat.S_ISREG(st.st_mode):
        return None
    h = hashlib.sha256()
    with open(p, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return {"size": st.st_size, "sha256": h.hexdigest()}


def _unchanged(folder: Path, rel: str, was, deep: bool) -> bool:
    """Whether ``rel`` is as the manifest entry ``was`` says gpcemu wrote it (``True``:
    an earlier version's manifest, which lists names alone); ``deep=False`` compares a
    regular file's size alone (the early check; the swap's is deep)."""
    if was is True:
        return True
    if not isinstance(was, dict):
        return False
    try:
        if "size" in was:  # a regular file: the cheap test first
            st = os.lstat(folder / rel)
            if not stat.S_ISREG(st.st_mode) or st.st_size != was["size"]:
                return False
            if not deep:
                return True
        return _fingerprint(folder / rel) == was
    except OSError:
        return False


def _listed(folder: Path) -> dict:
    try:
        with open(folder / MANIFEST) as fh:
            files = json.load(fh)["files"]
    except (OSError, ValueError, KeyError, TypeError):
        return {}
    if isinstance(files, list):  # an earlier version's manifest: names alone
        return {f: True for f in files if isinstance(f, str)}
    return files if isinstance(files, dict) else {}


def foreign_entries(folder: Path, scratch: Iterable[str] = (), deep: bool = True) -> list[str]:
    """The files under an existing ``folder`` that gpcemu did not write there, or that
    changed since it did: all of them without a readable manifest; else those its
    manifest does not list, and those it lists with another size, hash or kind (named
    ``NAME (changed)``), apart from the ``scratch`` names (top-level entries a bundle's
    own make produces). ``deep=False``: a regular file judged by its size alone."""
    listed = _listed(folder)
    scratch = tuple(scratch)
    out = []
    for f in _files(folder):
        if f == MANIFEST or f.split("/")[0] in scratch:
            continue
        if f not in listed:
            out.append(f)
        elif not _unchanged(folder, f, listed[f], deep):
            out.append(f"{f} (changed)")
    return out


def write_manifest(tmp: Path) -> None:
    """Write ``tmp``'s manifest: every entry under it, fingerprinted, and the command."""
    files = {f: _fingerprint(tmp / f) for f in _files(tmp) if f != MANIFEST}
    doc = {"gpcemu": version(), "command": " ".join(_command), "files": files}
    with open(tmp / MANIFEST, "w") as fh:
        json.dump(doc, fh, indent=1)
        fh.write("\n")
