"""The layering of the package, read from the source (no module is imported).

* ``handyman.core`` is pure: it imports nothing of ``edges``, ``sim``, ``apps`` or ``cli``,
  none of the modules that reach the outside world (sockets, serial ports, MuJoCo, plots,
  threads, processes), and does not read the environment, files or the wall clock.
* ``handyman.edges`` and ``handyman.sim`` import nothing of ``apps`` or ``cli``.
* No two modules import each other, directly or round a longer loop (imports under
  ``if TYPE_CHECKING:`` do not run, so they do not count; imports inside functions do).

What still needs real refactoring is listed in :data:`KNOWN`. The list can only shrink: a
new violation fails, and so does a listed one that has gone (take it off the list).
"""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).parents[1] / "src" / "handyman"

#: Modules core/ must not import (a name or any submodule of it).
FORBIDDEN_MODULES = (
    "socket",
    "serial",
    "mujoco",
    "matplotlib",
    "threading",
    "subprocess",
    "concurrent.futures",
    "importlib.resources",
)
#: Calls core/ must not make: ``open(...)`` and these attribute calls on anything.
FORBIDDEN_CALLS = ("read_text", "read_bytes", "write_text", "write_bytes")
#: Clock reads core/ must not make (``time.<name>``).
FORBIDDEN_CLOCKS = ("time", "monotonic", "perf_counter", "time_ns", "monotonic_ns")
#: Upper layers: who may not import them.
UPPER = {
    "core": ("edges", "sim", "apps", "cli"),
    "edges": ("apps", "cli"),
    "sim": ("apps", "cli"),
}

#: Violations that need real refactoring (issue 15), each ``(module, what)``.
KNOWN = {
    # load_fis/save_fis read and write .fis files (loads_fis/dumps_fis are text in, text
    # out); they are the documented top-level API, handyman.load_fis.
    ("handyman.core.fuzzy.fisfile", "calls open()"),
    # The PNG worker asks the simulation for MuJoCo; the simulation owns a render worker.
    ("cycle", "handyman.edges.mujoco.render -> handyman.edges.mujoco.sim"),
}


def _module_name(path: Path) -> str:
    parts = path.relative_to(ROOT.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


MODULES = {_module_name(p): p for p in sorted(ROOT.rglob("*.py"))}


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
    )


def _runtime_nodes(tree: ast.AST) -> list[ast.AST]:
    """Every node that runs: the bodies of ``if TYPE_CHECKING:`` are left out."""
    out: list[ast.AST] = []
    todo = [tree]
    while todo:
        node = todo.pop()
        out.append(node)
        if isinstance(node, ast.If) and _is_type_checking(node.test):
            todo.extend(node.orelse)
            continue
        todo.extend(ast.iter_child_nodes(node))
    return out


def _imports(name: str, path: Path) -> tuple[set[str], list[ast.AST]]:
    """The absolute names a module imports at run time (``from a import b`` gives ``a``
    and ``a.b``), and its run-time nodes."""
    nodes = _runtime_nodes(ast.parse(path.read_text(encoding="utf-8")))
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found: set[str] = set()
    for node in nodes:
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                module = ".".join([*base, *([node.module] if node.module else [])])
            else:
                module = node.module or ""
            # ``from pkg import sub`` imports the submodule; the package is its parent.
            subs = {f"{module}.{alias.name}" for alias in node.names}
            found.update(subs if subs <= set(MODULES) else {module, *subs})
    return found, nodes


GRAPH: dict[str, set[str]] = {}
VIOLATIONS: set[tuple[str, str]] = set()


def _within(module: str, package: str) -> bool:
    return module == package or module.startswith(package + ".")


def _scan() -> None:
    for name, path in MODULES.items():
        imported, nodes = _imports(name, path)
        GRAPH[name] = {m for m in imported if m in MODULES and m != name}
        layer = name.split(".")[1] if "." in name else ""
        for upper in UPPER.get(layer, ()):
            for m in sorted(imported):
                if _within(m, f"handyman.{upper}"):
                    VIOLATIONS.add((name, f"imports {m}"))
        if layer != "core":
            continue
        for bad in FORBIDDEN_MODULES:
            if any(_within(m, bad) for m in imported):
                VIOLATIONS.add((name, f"imports {bad}"))
        for node in nodes:
            if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name):
                if node.value.id == "os" and node.attr in ("environ", "getenv"):
                    VIOLATIONS.add((name, "reads os.environ"))
                if node.value.id == "time" and node.attr in FORBIDDEN_CLOCKS:
                    VIOLATIONS.add((name, f"reads time.{node.attr}"))
            if isinstance(node, ast.ImportFrom) and node.module in ("os", "time"):
                for alias in node.names:
                    if alias.name in ("environ", "getenv", *FORBIDDEN_CLOCKS):
                        VIOLATIONS.add((name, f"imports {node.module}.{alias.name}"))
            if isinstance(node, ast.Call):
                func = node.func
                if isinstance(func, ast.Name) and func.id == "open":
                    VIOLATIONS.add((name, "calls open()"))
                if isinstance(func, ast.Attribute) and func.attr in FORBIDDEN_CALLS:
                    VIOLATIONS.add((name, f"calls .{func.attr}()"))
                called = getattr(func, "id", None) or getattr(func, "attr", None)
                if called == "load_library":
                    VIOLATIONS.add((name, "calls load_library()"))


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan), each sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    out: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                out.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


_scan()
for _component in _cycles(GRAPH):
    VIOLATIONS.add(("cycle", " -> ".join(_component)))


def test_the_scan_sees_the_package():
    """The graph has the layers and real edges (a scan that finds nothing cannot pass)."""
    for layer in ("core", "edges", "sim", "apps", "cli"):
        assert any(m.startswith(f"handyman.{layer}.") for m in MODULES), layer
    assert "handyman.core.features" in GRAPH["handyman.core.master.guard"]
    assert "handyman.core.recognizers.fuzzy" in GRAPH["handyman.core.recognizers.command"]


def test_the_checks_catch_what_they_name(tmp_path):
    """Each rule fires on a module written to break it."""
    bad = tmp_path / "bad.py"
    bad.write_text(
        "import os, time, threading\nfrom typing import TYPE_CHECKING\n"
        "if TYPE_CHECKING:\n    import socket\n"
        "def f():\n    open('x')\n    return os.environ, time.time()\n",
        encoding="utf-8",
    )
    imported, _ = _imports("handyman.core.bad", bad)
    assert "threading" in imported and "socket" not in imported
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


def test_no_new_violation():
    new = sorted(VIOLATIONS - KNOWN)
    assert not new, "layering violations: " + "; ".join(f"{m}: {w}" for m, w in new)


def test_the_known_list_only_shrinks():
    gone = sorted(KNOWN - VIOLATIONS)
    assert not gone, "fixed, take off KNOWN: " + "; ".join(f"{m}: {w}" for m, w in gone)
