"""The package's data flow: no import cycle between pneuvib's subpackages (function-local imports
included), and the machine layer imports none of the heavy backends."""

from __future__ import annotations

import ast
import subprocess
import sys

from conftest import REPOSITORY

PACKAGE = REPOSITORY / "pneuvib"


def stage(module: str) -> str:
    """pneuvib.<stage>.… → <stage> (a top-level module is a stage of its own)."""
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else parts[0]


def import_graph() -> dict[str, dict[str, str]]:
    """stage → {imported stage: where} over every import statement, at any depth of a module."""
    graph: dict[str, dict[str, str]] = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        module = ".".join(path.relative_to(REPOSITORY).with_suffix("").parts).removesuffix(".__init__")
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                targets = [node.module]
            elif isinstance(node, ast.Import):
                targets = [alias.name for alias in node.names]
            else:
                continue
            for target in targets:
                if target.startswith("pneuvib.") and stage(target) != stage(module):
                    graph.setdefault(stage(module), {}).setdefault(stage(target), f"{module} line {node.lineno}")
    return graph


def find_cycle(graph):
    """A cycle as a list of stages, or None (depth-first search)."""
    state, path = {}, []

    def visit(node):
        state[node] = "open"
        path.append(node)
        for successor in graph.get(node, {}):
            if state.get(successor) == "open":
                return path[path.index(successor) :] + [successor]
            if successor not in state:
                found = visit(successor)
                if found:
                    return found
        state[node] = "done"
        path.pop()
        return None

    for node in list(graph):
        if node not in state:
            found = visit(node)
            if found:
                return found
    return None


def test_the_subpackages_import_without_cycles():
    graph = import_graph()
    cycle = find_cycle(graph)
    where = [graph[a][b] for a, b in zip(cycle, cycle[1:])] if cycle else []
    assert cycle is None, f"import cycle {' -> '.join(cycle)}: " + "; ".join(where)


def module_graph() -> dict[str, dict[str, int]]:
    """module → {imported pneuvib module: line}, leaving out a package's edges to and from its own
    children (an ``__init__`` re-exports them)."""
    graph: dict[str, dict[str, int]] = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        module = ".".join(path.relative_to(REPOSITORY).with_suffix("").parts).removesuffix(".__init__")
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.ImportFrom) and node.level == 0 and node.module and node.module.startswith("pneuvib"):
                targets = [node.module] + [f"{node.module}.{alias.name}" for alias in node.names]
            elif isinstance(node, ast.Import):
                targets = [alias.name for alias in node.names if alias.name.startswith("pneuvib")]
            else:
                continue
            for target in targets:
                known = (REPOSITORY / (target.replace(".", "/") + ".py")).exists() or (REPOSITORY / target.replace(".", "/")).is_dir()
                related = module.startswith(target + ".") or target.startswith(module + ".")
                if known and target != module and not related:
                    graph.setdefault(module, {})[target] = node.lineno
    return graph


def test_the_modules_import_without_cycles():
    """Within a subpackage too (machine.parameters and machine.machine_file once imported each other)."""
    graph = module_graph()
    cycle = find_cycle(graph)
    assert cycle is None, "import cycle " + " -> ".join(cycle)


def test_the_cycle_finder_finds_a_planted_cycle():
    assert find_cycle({"a": {"b": ""}, "b": {"c": ""}, "c": {"a": ""}}) == ["a", "b", "c", "a"]
    assert find_cycle({"a": {"b": ""}, "b": {"c": ""}}) is None


def test_the_machine_layer_is_light():
    """A Dask worker that only loads machine files imports no Pinocchio, CasADi or meshcat."""
    code = (
        "import pneuvib.machine, pneuvib.machine.design_parameters, sys; "
        "heavy = {'pinocchio', 'casadi', 'meshcat'} & set(sys.modules); assert not heavy, heavy"
    )
    completed = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert completed.returncode == 0, completed.stderr
    completed = subprocess.run(
        [sys.executable, "-c", "import pneuvib, sys; assert 'pinocchio' not in sys.modules"], capture_output=True, text=True
    )
    assert completed.returncode == 0, completed.stderr
