"""The layers import one way, folder by folder, with no cycle.

The import names carry the project's name and map to the layers' folders (``pyproject.toml``
's package-dir: ``gpcemu_firmware`` is ``firmware/``, ``gpcemu_emulator`` ``emulator/``,
``gpcemu`` ``host_tools/``). Inside ``gpcemu`` each folder is a room with a rank
(:data:`LAYERS`): a module imports its own room or a room of a lower rank, never one above
or beside it. Read from the source with ``ast``: every import of a project module, at module
level or inside a function, is an edge of the module graph.
"""

from __future__ import annotations

import ast
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

from gpcemu_testing import ROOT

FOLDERS: dict[str, str] = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"][
    "setuptools"
]["package-dir"]
"""Import name -> folder, as the package is built."""
BARE = ("firmware", "emulator", "host_tools", "tests")
"""Names no code imports: the folders' own names (not installed) and the test folder
(its helpers are ``gpcemu_testing``)."""
LAYERS: list[tuple[str, ...]] = [
    ("gpcemu_firmware",),
    ("gpcemu_emulator",),
    ("gpcemu",),
    ("gpcemu.output",),
    ("gpcemu.core.design",),
    ("gpcemu.core",),
    ("gpcemu.handoff", "gpcemu.fpga"),
    ("gpcemu.targets", "gpcemu.campaigns"),
    ("gpcemu.experiments",),
    ("gpcemu.api",),
    ("gpcemu.cli",),
]
"""The rooms from the bottom up: the firmware; the emulated hardware; the package's face
(the program's first code, the kernel-cache guard, the version); the output layer
(folders written by content, strict JSON, the errors a user sees); the design (typed
parts in, matrices, words and bounds out: it reads no configuration); the core
(configuration, its plan, build, simulation, metrics); the C handoff and the FPGA handoff;
the targets the C runs on and the campaigns' engine; the experiments (paper, bench); the
library surface; the command line. Rooms of one rank do not import each other."""
RANK = {room: rank for rank, rooms in enumerate(LAYERS) for room in rooms}
TOOLS = tuple(room for room, rank in RANK.items() if rank > RANK["gpcemu.core"])
LAZY_OK = {"gpcemu.api", "gpcemu_emulator.controller"} | {
    "gpcemu.cli" + (f".{p.stem}" if p.stem != "__init__" else "")
    for p in (ROOT / FOLDERS["gpcemu"] / "cli").glob("*.py")
}
"""Modules allowed to import project modules inside functions: the command line imports
each command's module when that command runs, to keep start-up light; the library
surface (``gpcemu.api``) imports a tool (C, HDL, campaigns) when it is called; the
emulator's controller imports an arithmetic's firmware steps when a loop of that
arithmetic compiles (each step module compiles or loads its kernels at import)."""


FACE = {"gpcemu", "gpcemu.program", "gpcemu.version"}
"""The package's face, one room: its ``__init__``, the program's first code, the version."""


def room(module: str) -> str | None:
    """The room of ``module``: the longest room name it is or lies under (the face,
    ``gpcemu``, holds only :data:`FACE`)."""
    if module in FACE:
        return "gpcemu"
    best = None
    for r in RANK:
        if module == r or (r != "gpcemu" and module.startswith(r + ".")):
            best = r if best is None or len(r) > len(best) else best
    return best


def module_name(path: Path, root: Path) -> str:
    rel = path.relative_to(root)
    name = next(n for n, folder in FOLDERS.items() if rel.parts[0] == folder)
    parts = [name, *rel.with_suffix("").parts[1:]]
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def project_imports(tree: ast.AST) -> list[tuple[str, bool]]:
    """``(module, inside a function)`` for every import of a project module."""
    out = []

    def visit(node, in_func):
        for child in ast.iter_child_nodes(node):
            nested = in_func or isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef))
            if isinstance(child, ast.Import):
                out.extend((a.name, in_func) for a in child.names)
            elif isinstance(child, ast.ImportFrom) and child.module and child.level == 0:
                out.append((child.module, in_func))
                out.extend((f"{child.module}.{a.name}", in_func) for a in child.names)
            visit(child, nested)

    visit(tree, False)
    return [(m, f) for m, f in out if m.split(".")[0] in (*FOLDERS, *BARE)]


def graph(root: Path) -> dict[str, list[tuple[str, bool]]]:
    mods = {}
    for folder in FOLDERS.values():
        for path in sorted((root / folder).rglob("*.py")):
            if "templates" in path.parts:  # a bundle's files, run in the bundle
                continue
            mods[module_name(path, root)] = project_imports(ast.parse(path.read_text()))
    # keep only edges to modules (``from pkg import mod`` names a module; a name that is
    # not one is an attribute of the module before it)
    return {
        m: [(t if t in mods else t.rsplit(".", 1)[0], f) for t, f in edges]
        for m, edges in mods.items()
    }


def violations(g: dict[str, list[tuple[str, bool]]]) -> list[str]:
    bad = []
    for mod, edges in g.items():
        here = room(mod)
        if here is None:
            bad.append(f"{mod} lies in no room of LAYERS")
            continue
        for target, in_func in edges:
            there = room(target)
            if target.split(".")[0] in BARE:
                bad.append(f"{mod} imports {target}: a bare name (import it as gpcemu*)")
            elif there is None:
                bad.append(f"{mod} imports {target}, which lies in no room of LAYERS")
            elif there != here and RANK[there] >= RANK[here]:
                side = "beside" if RANK[there] == RANK[here] else "above"
                bad.append(f"{mod} imports {target}: {there} lies {side} {here}")
            if in_func and mod not in LAZY_OK:
                bad.append(f"{mod} imports {target} inside a function")
    return bad


def cycles(g: dict[str, list[tuple[str, bool]]]) -> list[list[str]]:
    found, state = [], {}

    def dfs(m, stack):
        state[m] = 1
        for t, _ in g.get(m, []):
            if t == m or t not in g:
                continue
            if state.get(t) == 1:
                found.append(stack[stack.index(t) :] + [t])
            elif t not in state:
                dfs(t, stack + [t])
        state[m] = 2

    for m in g:
        if m not in state:
            dfs(m, [m])
    return found


def test_imports_go_one_way_without_function_level_imports():
    assert violations(graph(ROOT)) == []


def test_no_import_cycle():
    assert cycles(graph(ROOT)) == []


PLANTED = [
    ("emulator/bad.py", "from gpcemu.core.config import resolve\n"),  # up
    ("firmware/bad.py", "import gpcemu_emulator.pwm\n"),  # up
    ("host_tools/bad.py", "def f():\n    from gpcemu.core import config\n"),  # in a function
    ("host_tools/campaigns/bad.py", "from gpcemu.experiments import paper\n"),  # up
    ("host_tools/campaigns/bad2.py", "from gpcemu.targets import run\n"),  # beside
    ("host_tools/core/simulate.py", "from gpcemu.handoff import cycles\n"),  # up
    ("host_tools/core/design/bad.py", "import gpcemu.fpga.vcd\n"),  # up
    ("host_tools/core/design/bad2.py", "from gpcemu.core.config import Config\n"),  # up
    ("host_tools/output/bad.py", "from gpcemu.core import config\n"),  # up
    ("host_tools/core/bad.py", "import host_tools.output\n"),  # a bare name
    ("emulator/bad.py", "from firmware import layout\n"),  # a bare name
    ("host_tools/loose/bad.py", "import gpcemu.core\n"),  # a new room not ranked
]


def _house(root: Path) -> None:
    """A skeleton of the real folders, each module the planted lines name."""
    for folder in FOLDERS.values():
        (root / folder).mkdir()
        (root / folder / "__init__.py").write_text("")
    for sub in (
        "output",
        "core",
        "core/design",
        "handoff",
        "fpga",
        "targets",
        "campaigns",
        "experiments",
    ):
        (root / "host_tools" / sub).mkdir()
        (root / "host_tools" / sub / "__init__.py").write_text("")
    for f in (
        "core/config.py",
        "experiments/paper.py",
        "handoff/cycles.py",
        "fpga/vcd.py",
        "targets/run.py",
    ):
        (root / "host_tools" / f).write_text("")
    (root / "emulator" / "pwm.py").write_text("")
    (root / "firmware" / "layout.py").write_text("")


@pytest.mark.parametrize("planted,expect", PLANTED)
def test_the_checks_catch_a_wrong_way_import(tmp_path, planted, expect):
    _house(tmp_path)
    (tmp_path / planted).parent.mkdir(exist_ok=True)
    (tmp_path / planted).write_text(expect)
    mod = module_name(tmp_path / planted, tmp_path)
    bad = violations(graph(tmp_path))
    assert bad and all(b.startswith(mod + " ") for b in bad), bad


def test_the_skeleton_alone_is_clean(tmp_path):
    """The planted cases fail for their line, not for the skeleton around them."""
    _house(tmp_path)
    assert violations(graph(tmp_path)) == []


def test_the_cycle_check_catches_a_cycle(tmp_path):
    _house(tmp_path)
    (tmp_path / "host_tools" / "core" / "a.py").write_text("from gpcemu.core import b\n")
    (tmp_path / "host_tools" / "core" / "b.py").write_text("import gpcemu.core.a\n")
    assert cycles(graph(tmp_path)) != []


def test_no_code_or_test_imports_a_bare_name():
    """Nor the tests, the scripts or the examples: ``firmware``, ``emulator``,
    ``host_tools`` are folders, not import names, and ``tests`` is not a package."""
    bad = []
    for folder in ("tests", "scripts", "examples"):
        for path in sorted((ROOT / folder).rglob("*.py")):
            for target, _ in project_imports(ast.parse(path.read_text())):
                if target.split(".")[0] in BARE:
                    bad.append(f"{path.relative_to(ROOT)} imports {target}")
    assert bad == []


def test_the_simulation_loads_no_tool():
    """``import gpcemu.core.simulate`` in a fresh process loads none of the tools."""
    code = (
        "import sys, gpcemu.core.simulate; print([m for m in sys.modules if "
        f"m.startswith({TOOLS!r})])"
    )
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT)
    assert p.returncode == 0 and p.stdout.strip() == "[]", p.stdout + p.stderr


def test_the_import_name_links_agree_with_the_package_dirs():
    """``.import-names/`` (what pyright and scripts/compare_outputs.py read) links each
    import name to the folder pyproject.toml maps it to, and holds no other name."""
    links = {p.name: p for p in (ROOT / ".import-names").iterdir() if p.is_symlink()}
    assert set(links) == set(FOLDERS)
    for name, link in links.items():
        assert link.resolve() == (ROOT / FOLDERS[name]).resolve(), name
