"""Reading Numba's LLVM IR in the tests: a function's own body, its basic blocks, which
blocks lie on a loop (a cycle of the control-flow graph), and what they call."""

from __future__ import annotations

import re

REFCOUNT = re.compile(r"@NRT_(incref|decref)\b")


def functions(module: str) -> dict[str, str]:
    """Every function defined in ``module``, by (mangled) name."""
    out = {}
    for f in re.split(r"\n(?=define )", module):
        m = re.match(r"define [^@]*@([\w.$]+)", f)
        if m:
            out[m.group(1)] = f
    return out


def own(module: str, mangled_part: str) -> list[str]:
    """The bodies whose name contains ``mangled_part``, the CPython and C wrappers left out."""
    return [
        f
        for name, f in functions(module).items()
        if mangled_part in name and not name.startswith(("_ZN7cpython", "cfunc."))
    ]


def blocks(func: str) -> dict[str, list[str]]:
    """The function's basic blocks: label to lines."""
    out: dict[str, list[str]] = {}
    cur, body = "entry", []
    for line in func.split("\n")[1:]:
        m = re.match(r'^("?[\w.$-]+"?):', line)
        if m:
            out[cur] = body
            cur, body = m.group(1).strip('"'), []
        else:
            body.append(line)
    out[cur] = body
    return out


def successors(body: list[str]) -> list[str]:
    """Where a block's terminator (br, switch) can go."""
    targets: list[str] = []
    in_switch = False
    for line in body:
        s = line.strip()
        if s.startswith(("br ", "switch ", "indirectbr ")) or in_switch:
            targets += [t.strip('"') for t in re.findall(r'label %("?[\w.$-]+"?)', s)]
            in_switch = (s.startswith("switch ") or in_switch) and not s.endswith("]")
    return targets


def loop_blocks(func: str) -> set[str]:
    """The blocks on some cycle of the control-flow graph (Tarjan's strongly connected
    components, iteratively): every block a loop can execute more than once."""
    bl = blocks(func)
    graph = {b: [t for t in successors(body) if t in bl] for b, body in bl.items()}
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    cyclic: set[str] = set()
    counter = 0
    for root in graph:
        if root in index:
            continue
        work = [(root, iter(graph[root]))]
        index[root] = low[root] = counter
        counter += 1
        stack.append(root)
        on_stack.add(root)
        while work:
            v, it = work[-1]
            for w in it:
                if w not in index:
                    index[w] = low[w] = counter
                    counter += 1
                    stack.append(w)
                    on_stack.add(w)
                    work.append((w, iter(graph[w])))
                    break
                if w in on_stack:
                    low[v] = min(low[v], index[w])
            else:
                work.pop()
                if work:
                    low[work[-1][0]] = min(low[work[-1][0]], low[v])
                if low[v] == index[v]:
                    comp = []
                    while True:
                        w = stack.pop()
                        on_stack.discard(w)
                        comp.append(w)
                        if w == v:
                            break
                    if len(comp) > 1 or v in graph[v]:
                        cyclic.update(comp)
    return cyclic


def refcounts_in_loops(func: str) -> list[str]:
    """The reference-count calls on a loop of ``func``, as ``block: line``."""
    bl = blocks(func)
    return [
        f"{b}: {line.strip()}" for b in loop_blocks(func) for line in bl[b] if REFCOUNT.search(line)
    ]


def calls_in_loops(func: str) -> set[str]:
    """The functions called from a loop of ``func``."""
    bl = blocks(func)
    return {
        name
        for b in loop_blocks(func)
        for line in bl[b]
        for name in re.findall(r"call [^@]*@([\w.$]+)", line)
    }
