"""The package's import graph (issue #12): no cycles, drivers apart, no private names across modules.

Reference: the source itself, parsed with :mod:`ast` (no import is executed).  Every
``import rotorsim.x`` / ``from .x import y`` inside ``rotorsim/`` is an edge of the graph
(``from . import x`` counts as an edge to ``rotorsim.x``), wherever it appears (function
bodies included: a lazy import is still a dependency).
"""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1] / "rotorsim"


def _module_name(path: Path) -> str:
    parts = ["rotorsim", *path.relative_to(ROOT).with_suffix("").parts]
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def _modules() -> dict[str, Path]:
    return {_module_name(p): p for p in ROOT.rglob("*.py")}


def _resolve(module: str, is_package: bool, level: int, name: str | None) -> str:
    base = module.split(".") if is_package else module.split(".")[:-1]
    if level > 1:
        base = base[: len(base) - (level - 1)]
    return ".".join(base + ([name] if name else []))


def _imports(modules: dict[str, Path]):
    """(importer, imported module, imported names) for every import inside rotorsim."""
    out = []
    for module, path in modules.items():
        tree = ast.parse(path.read_text(encoding="utf-8"))
        is_package = path.name == "__init__.py"
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                for alias in node.names:
                    if alias.name.startswith("rotorsim"):
                        out.append((module, alias.name, ()))
            elif isinstance(node, ast.ImportFrom):
                target = _resolve(module, is_package, node.level, node.module) if node.level else (node.module or "")
                if not target.startswith("rotorsim"):
                    continue
                names = tuple(a.name for a in node.names)
                if target in modules and not any(f"{target}.{n}" in modules for n in names):
                    out.append((module, target, names))
                else:
                    for n in names:  # from package import submodule
                        sub = f"{target}.{n}"
                        out.append((module, sub if sub in modules else target, (n,) if sub not in modules else ()))
    return out


def _graph():
    modules = _modules()
    graph = {m: set() for m in modules}
    for importer, target, _ in _imports(modules):
        while target not in modules and "." in target:
            target = target.rsplit(".", 1)[0]
        if target in modules and target != importer:
            graph[importer].add(target)
    return graph


def test_the_import_graph_has_no_cycle():
    graph = _graph()
    state, stack, cycles = {}, [], []

    def visit(m):
        state[m] = "open"
        stack.append(m)
        for n in sorted(graph[m]):
            if state.get(n) == "open":
                cycles.append(stack[stack.index(n) :] + [n])
            elif n not in state:
                visit(n)
        stack.pop()
        state[m] = "done"

    for m in sorted(graph):
        if m not in state:
            visit(m)
    # A package's __init__ re-exporting its submodules is not a cycle through them.
    cycles = [c for c in cycles if not all(a.startswith(b + ".") or b.startswith(a + ".") for a, b in zip(c, c[1:]))]
    assert not cycles, "import cycles: " + "; ".join(" -> ".join(c) for c in cycles)


def test_the_drivers_do_not_import_each_other():
    graph = _graph()
    assert "rotorsim.stepper" not in graph["rotorsim.simulate"]
    assert "rotorsim.simulate" not in graph["rotorsim.stepper"]
    for m in graph:
        if m.startswith("rotorsim.timedomain"):
            assert not graph[m] & {"rotorsim.simulate", "rotorsim.stepper"}, m


#: Known exceptions, owned by other work (to be removed there): the FMU builder reads the
#: scenario loader's field reader.
KNOWN_PRIVATE_IMPORTS = {("rotorsim.fmubuild", "_Reader")}


def test_no_private_name_is_imported_from_another_module():
    modules = _modules()
    bad = [
        f"{importer} imports {name} from {target}"
        for importer, target, names in _imports(modules)
        for name in names
        if name.startswith("_")
        and not name.startswith("__")
        and target != importer
        and (importer, name) not in KNOWN_PRIVATE_IMPORTS
    ]
    assert not bad, bad
