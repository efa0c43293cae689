"""The layers import one way: firmware <- emulator <- host_tools, with no cycle.

Read from the source with ``ast``: every import of a project module, at module level
or inside a function, is an edge of the module graph.
"""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

from tests.conftest import ROOT

PACKAGES = ("firmware", "emulator", "host_tools")
MAY_IMPORT = {
    "firmware": {"firmware"},
    "emulator": {"firmware", "emulator"},
    "host_tools": {"firmware", "emulator", "host_tools"},
}
TOOLS = ("host_tools.handoff", "host_tools.fpga", "host_tools.campaigns", "host_tools.experiments")
CORE = (
    "host_tools.schema",
    "host_tools.config",
    "host_tools.derived",
    "host_tools.design",
    "host_tools.build",
    "host_tools.simulate",
    "host_tools.metrics",
    "host_tools.stream_metrics",
)
NOT_FROM: dict[str, tuple[str, ...]] = {
    "host_tools.campaigns": ("host_tools.experiments",),
    **{core: TOOLS for core in CORE},
}
"""Within host_tools: the experiments (the paper, the bench) use the campaigns' engine,
never the reverse; the core (configuration, design, build, simulation, metrics) imports
none of the tools (the C handoff and its compiler, the FPGA, the campaigns, the
experiments), so a simulation, and a Dask worker, never loads a compiler or shells out."""
LAZY_OK = {
    "host_tools.cli",
    "host_tools.cli.app",
    "host_tools.cli.simulate",
    "host_tools.cli.sweep",
    "host_tools.cli.tune",
    "host_tools.cli.quantize",
    "host_tools.cli.bench",
    "host_tools.cli.codegen",
    "host_tools.cli.hdl",
    "host_tools.cli.paper",
    "host_tools.cli.sil",
    "host_tools.cli.common",
    "host_tools.api",
}
"""Modules allowed to import project modules inside functions: the command line imports
each command's module when that command runs, to keep start-up light; the library
surface (``host_tools.api``) imports a tool (C, HDL, campaigns) when it is called."""


def module_name(path: Path, root: Path) -> str:
    parts = list(path.relative_to(root).with_suffix("").parts)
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
    return [(m, f) for m, f in out if m.split(".")[0] in PACKAGES]


def graph(root: Path) -> dict[str, list[tuple[str, bool]]]:
    mods = {}
    for pkg in PACKAGES:
        for path in sorted((root / pkg).rglob("*.py")):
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
        layer = mod.split(".")[0]
        for target, in_func in edges:
            if target.split(".")[0] not in MAY_IMPORT[layer]:
                bad.append(
                    f"{mod} imports {target}: {layer} may import only "
                    f"{', '.join(sorted(MAY_IMPORT[layer]))}"
                )
            for src, dsts in NOT_FROM.items():
                for dst in dsts:
                    if (mod == src or mod.startswith(src + ".")) and target.startswith(dst):
                        bad.append(f"{mod} imports {target}: {src} may not import {dst}")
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


@pytest.mark.parametrize(
    "planted,expect",
    [
        ("emulator/bad.py", "from host_tools.config import resolve\n"),
        ("firmware/bad.py", "import emulator.pwm\n"),
        ("host_tools/bad.py", "def f():\n    from host_tools import config\n"),
        ("host_tools/campaigns/bad.py", "from host_tools.experiments import paper\n"),
        ("host_tools/simulate.py", "from host_tools.handoff import cycles\n"),
        ("host_tools/design/bad.py", "import host_tools.fpga.vcd\n"),
    ],
)
def test_the_checks_catch_a_wrong_way_import(tmp_path, planted, expect):
    for pkg in PACKAGES:
        (tmp_path / pkg).mkdir()
        (tmp_path / pkg / "__init__.py").write_text("")
    (tmp_path / "host_tools" / "config.py").write_text("")
    (tmp_path / "emulator" / "pwm.py").write_text("")
    for sub in ("campaigns", "experiments", "handoff", "fpga", "design"):
        (tmp_path / "host_tools" / sub).mkdir()
        (tmp_path / "host_tools" / sub / "__init__.py").write_text("")
    (tmp_path / "host_tools" / "experiments" / "paper.py").write_text("")
    (tmp_path / "host_tools" / "handoff" / "cycles.py").write_text("")
    (tmp_path / "host_tools" / "fpga" / "vcd.py").write_text("")
    (tmp_path / planted).write_text(expect)
    bad = violations(graph(tmp_path))
    assert bad and all(b.startswith(planted[:-3].replace("/", ".") + " ") for b in bad)


def test_the_cycle_check_catches_a_cycle(tmp_path):
    for pkg in PACKAGES:
        (tmp_path / pkg).mkdir()
    (tmp_path / "host_tools" / "a.py").write_text("from host_tools import b\n")
    (tmp_path / "host_tools" / "b.py").write_text("import host_tools.a\n")
    assert cycles(graph(tmp_path)) != []


def test_the_simulation_loads_no_tool():
    """``import host_tools.simulate`` in a fresh process loads none of the tools."""
    code = (
        "import sys, host_tools.simulate; print([m for m in sys.modules if "
        f"m.startswith({TOOLS!r})])"
    )
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT)
    assert p.returncode == 0 and p.stdout.strip() == "[]", p.stdout + p.stderr
