"""The public API: every name the docs give exists and is what they say, and what each
module's ``__all__`` lists is there.

The documented names are read from README.md and docs/*.md: each Python block's (and
each ``python - <<'EOF'`` measurement script's) imports (``from handyman.glove import
open_glove``, ``import handyman``) and the ``handyman.…`` attributes it uses, and every
inline code span that is a dotted ``handyman.…`` name (with
or without a call, as in ``handyman.gestures.load_library(path=None)``). A name shown
called must be callable. A documented name re-exported from an old path with a
deprecation warning still counts as there.
"""

from __future__ import annotations

import ast
import importlib
import pkgutil
import re
import subprocess
import sys
import warnings
from pathlib import Path

import pytest

import handyman
import handyman.errors

ROOT = Path(__file__).parents[1]
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
#: The names the README's "Python API" section shows: the parser must find them.
README_API = {
    "handyman.load_fis",
    "handyman.glove.open_glove",
    "handyman.core.recognizers.make_recognizer",
}

_FENCE = re.compile(r"^```python\n(.*?)^```", re.S | re.M)
_HEREDOC = re.compile(r"^python3? - <<'?EOF'?\n(.*?)^EOF$", re.S | re.M)
# A code span that is a dotted name, or a dotted name called: `handyman.a.b` `handyman.a.b(x)`
_SPAN = re.compile(r"`(handyman(?:\.[A-Za-z_]\w*)+)(\(|`)")


def _dotted(node: ast.expr) -> str | None:
    """``a.b.c`` for an attribute chain on a plain name, else None."""
    parts = []
    while isinstance(node, ast.Attribute):
        parts.append(node.attr)
        node = node.value
    return ".".join([node.id, *reversed(parts)]) if isinstance(node, ast.Name) else None


def _from_block(code: str) -> dict[str, bool]:
    """Dotted handyman name → shown called, for one Python block."""
    tree = ast.parse(code)
    local: dict[str, str] = {}  # name bound by an import → its dotted name
    names: dict[str, bool] = {}
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("handyman"):
            for alias in node.names:
                local[alias.asname or alias.name] = f"{node.module}.{alias.name}"
        elif isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.split(".")[0] == "handyman":
                    local[alias.asname or alias.name.split(".")[0]] = alias.name.split(".")[0]
                    names.setdefault(alias.name, False)
    for dotted in local.values():
        names.setdefault(dotted, False)
    called = {id(n.func) for n in ast.walk(tree) if isinstance(n, ast.Call)}
    for node in ast.walk(tree):
        if isinstance(node, ast.Attribute | ast.Name):
            dotted = _dotted(node)
            head = dotted.split(".")[0] if dotted else None
            if head in local:
                full = local[head] + dotted[len(head) :]
                # handyman.load_fis, not handyman.load_fis(...).evaluate: attributes of
                # results are not names of the package.
                if isinstance(node, ast.Name) or local[head] == "handyman":
                    names[full] = names.get(full, False) or id(node) in called
    return {n: c for n, c in names.items() if n.startswith("handyman")}


def documented_names() -> dict[str, tuple[bool, str]]:
    """Every documented dotted name → (shown called somewhere, first doc naming it)."""
    found: dict[str, tuple[bool, str]] = {}

    def add(name: str, called: bool, where: str) -> None:
        was_called, first = found.get(name, (False, where))
        found[name] = (was_called or called, first)

    for doc in DOCS:
        text = doc.read_text(encoding="utf-8")
        where = str(doc.relative_to(ROOT))
        for block in [*_FENCE.finditer(text), *_HEREDOC.finditer(text)]:
            for name, called in _from_block(block.group(1)).items():
                add(name, called, where)
        for span in _SPAN.finditer(text):
            add(span.group(1), span.group(2) == "(", where)
    return found


DOCUMENTED = documented_names()


def resolve(dotted: str):
    """The object a dotted name names: the longest importable module, then attributes.

    Skips when an optional third-party package the module needs is missing; fails when
    a handyman module or attribute is.
    """
    parts = dotted.split(".")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)  # an old path kept for a release
        for i in range(len(parts), 0, -1):
            module = ".".join(parts[:i])
            try:
                obj = importlib.import_module(module)
            except ModuleNotFoundError as exc:
                if exc.name == module:
                    continue  # not a module: an attribute of a shorter one
                if exc.name and exc.name.split(".")[0] != "handyman":
                    pytest.skip(f"{module} needs {exc.name}, not installed here")
                raise
            for k, attr in enumerate(parts[i:], i):
                assert hasattr(obj, attr), f"{'.'.join(parts[:k])} has no {attr!r}"
                obj = getattr(obj, attr)
            return obj
    raise AssertionError(f"{dotted}: no such module")


def test_the_docs_are_read():
    """The parser finds the README's own example, and the docs name many more."""
    assert set(DOCUMENTED) >= README_API
    assert len(DOCUMENTED) > 50


@pytest.mark.parametrize("name", sorted(DOCUMENTED))
def test_documented_name_exists_and_is_what_the_docs_show(name):
    called, where = DOCUMENTED[name]
    obj = resolve(name)
    if called:
        assert callable(obj), f"{where} calls {name}, which is a {type(obj).__name__}"
    if name.rsplit(".", 1)[-1].endswith(("Error", "Warning")):
        assert isinstance(obj, type) and issubclass(obj, Exception), f"{where}: {name}"


def test_the_readme_names_are_the_package_s_own():
    """``handyman.load_fis`` is the fuzzy package's reader (re-exported, not a copy)."""
    import handyman.fuzzy

    assert handyman.load_fis is handyman.fuzzy.load_fis
    assert resolve("handyman.glove.open_glove").__name__ == "open_glove"
    assert resolve("handyman.core.recognizers.make_recognizer").__name__ == "make_recognizer"


def _public_modules() -> list[str]:
    return sorted(
        m.name
        for m in pkgutil.walk_packages(handyman.__path__, "handyman.")
        if not any(part.startswith("_") for part in m.name.split("."))
    )


@pytest.mark.parametrize("module", ["handyman", *_public_modules()])
def test_every_name_in_all_is_there(module):
    mod = resolve(module)
    names = getattr(mod, "__all__", None)
    if names is None:
        return  # no declared public names: nothing to hold the module to
    assert len(set(names)) == len(names), f"{module}.__all__ repeats a name"
    missing = [n for n in names if not hasattr(mod, n)]
    assert not missing, f"{module}.__all__ lists {missing}, which it does not define"


def test_all_sorted_and_present():
    assert list(handyman.__all__) == sorted(handyman.__all__)
    for name in handyman.__all__:
        assert hasattr(handyman, name), name


def test_every_error_derives_from_base():
    for name in handyman.errors.__all__:
        obj = getattr(handyman.errors, name)
        if name.endswith("Warning"):
            assert issubclass(obj, handyman.errors.HandymanWarning)
            assert issubclass(obj, UserWarning)
        else:
            assert issubclass(obj, handyman.errors.HandymanError), name


def test_error_tree_documented():
    doc = handyman.errors.__doc__
    for name in handyman.errors.__all__:
        if not name.endswith("Warning"):
            assert name in doc, f"{name} missing from the tree in errors.py's docstring"


def test_data_file_error_message_names_place():
    err = handyman.errors.FisFormatError("bad thing", source="x.fis", line=7)
    assert str(err) == "x.fis:7: bad thing"
    assert (err.source, err.line, err.problem) == ("x.fis", 7, "bad thing")
    err = handyman.errors.RecordingError("not a number", source="r.csv", line=3, column="IndexMCP")
    assert str(err) == "r.csv:3: column IndexMCP: not a number"


def test_core_imports_without_optional_packages():
    # The core must not import heavy optional dependencies at import time (CLI start-up,
    # and the core must work with numpy alone). A fresh interpreter makes this exact.
    code = (
        "import sys, handyman, handyman.fuzzy, handyman.cli; "
        "print(','.join(m for m in ('serial', 'mujoco', 'matplotlib', 'scipy', 'numba', 'rich') "
        "if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == ""
