"""Package structure: the import graph of rotormodel has no cycle and no arrow back.

Oracle: the import statements themselves, read with ``ast`` (no module is
imported). Every ``import`` / ``from ... import`` counts, at module level and
inside functions (a lazy import is still a dependency), except

* the body of ``if TYPE_CHECKING:`` (never run), and
* the body of a module-level ``def __getattr__`` (PEP 562): it resolves a
  name at attribute access, after both modules are loaded (the lazy public
  names of ``rotormodel``, the deprecated names of ``elements.disc``).
"""

from __future__ import annotations

import ast
import warnings
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "rotormodel"


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def _counted_nodes(tree: ast.Module):
    """The statements whose imports count (see the module docstring)."""
    skip = set()
    for node in tree.body:
        if isinstance(node, ast.FunctionDef) and node.name == "__getattr__":
            skip.add(id(node))
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            skip.add(id(node))
    stack = [n for n in tree.body if id(n) not in skip]
    while stack:
        node = stack.pop()
        yield node
        stack.extend(ast.iter_child_nodes(node))


def _imports(path: Path, *, counted_only: bool = True) -> set[str]:
    """Absolute names of the modules (or packages) that ``path`` imports."""
    tree = ast.parse(path.read_text())
    this = _module_name(path)
    package = this if path.name == "__init__.py" else this.rpartition(".")[0]
    nodes = _counted_nodes(tree) if counted_only else ast.walk(tree)
    out = set()
    for node in nodes:
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[:len(package.split(".")) - node.level + 1]
                base = ".".join(base + ([node.module] if node.module else []))
            else:
                base = node.module
            out.add(base)
            out.update(f"{base}.{a.name}" for a in node.names)   # `from pkg import module`
    return out


def _graph() -> dict[str, set[str]]:
    modules = {_module_name(p): p for p in PACKAGE.rglob("*.py")}
    return {m: {i for i in _imports(p) if i in modules and i != m} for m, p in modules.items()}


def _find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    state, path = {}, []

    def visit(m):
        state[m] = "open"
        path.append(m)
        for n in sorted(graph[m]):
            if state.get(n) == "open":
                return path[path.index(n):] + [n]
            if n not in state:
                found = visit(n)
                if found:
                    return found
        state[m] = "done"
        path.pop()
        return None

    for m in sorted(graph):
        if m not in state:
            found = visit(m)
            if found:
                return found
    return None


def test_the_graph_reader_sees_a_cycle():
    # the checker can fail: a two-module cycle and a self-contained chain
    assert _find_cycle({"a": {"b"}, "b": {"a"}}) == ["a", "b", "a"]
    assert _find_cycle({"a": {"b"}, "b": {"c"}, "c": set()}) is None
    graph = _graph()
    assert "rotormodel.elements.disc" in graph["rotormodel.elements.blade_row"]
    assert {"rotormodel.elements.disc", "rotormodel.elements.blade_row"} <= \
        graph["rotormodel.elements.transition"]


def test_rotormodel_import_graph_has_no_cycle():
    assert _find_cycle(_graph()) is None


def test_rotormodel_imports_neither_controllers_nor_fmu():
    # every import statement, the lazy and type-checking ones included
    for path in PACKAGE.rglob("*.py"):
        for name in _imports(path, counted_only=False):
            top = name.split(".")[0]
            assert top not in ("controllers", "fmu"), f"{path.relative_to(ROOT)} imports {name}"


def test_harmonic_elements_do_not_import_the_transition():
    graph = _graph()
    for m in ("rotormodel.elements.disc", "rotormodel.elements.blade_row",
              "rotormodel.elements._harmonic", "rotormodel.elements.base"):
        assert "rotormodel.elements.transition" not in graph[m]


@pytest.mark.parametrize("name", ["row_rim_pull", "disc_blade_transition"])
def test_moved_transition_names_keep_their_old_path(name):
    import rotormodel.elements.disc as disc
    import rotormodel.elements.transition as transition

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        old = getattr(disc, name)
    assert old is getattr(transition, name)
    assert [w.category for w in caught] == [DeprecationWarning]
    with pytest.raises(AttributeError):
        disc.no_such_name
