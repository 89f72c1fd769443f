"""The HTML page of a report: cells rendered from ``results.json`` by key, tables, figures
and the provenance block, plus the small formatting both pages and the summary share."""

from __future__ import annotations

import html
import json
import platform
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from ... import __version__

__all__ = [
    "Page",
    "format_duration",
    "format_size",
    "format_value",
    "lookup",
    "provenance",
    "write_json",
]

_MISSING = "–"

_CSS = """
body { font-family: system-ui, -apple-system, "Segoe UI", sans-serif; margin: 2em auto;
       max-width: 1150px; padding: 0 1em; color: #222; line-height: 1.45; }
h1 { font-size: 1.6em; margin-bottom: 0.2em; }
h2 { margin-top: 1.8em; border-bottom: 1px solid #ddd; }
table { border-collapse: collapse; margin: 0.8em 0; font-size: 0.9em; }
th, td { border: 1px solid #ccc; padding: 0.25em 0.55em; vertical-align: top; }
thead th { background: #f3f3f3; } td { text-align: right; font-variant-numeric: tabular-nums; }
td.text { text-align: left; }
th[scope=row] { text-align: left; font-weight: normal; background: #fafafa; }
figure { margin: 1em 0; } figure img { max-width: 100%; border: 1px solid #eee; }
figcaption { font-size: 0.9em; color: #555; }
.agrees, .partly, .differs { text-align: left; }
.agrees { color: #1a7f37; font-weight: bold; } .partly { color: #9a6700; font-weight: bold; }
.differs { color: #cf222e; font-weight: bold; }
.row { display: flex; flex-wrap: wrap; gap: 1em; } .row figure { flex: 1 1 45%; margin: 0; }
.snaps { display: flex; flex-wrap: wrap; gap: 0.8em; } .snaps figure { width: 260px; margin: 0; }
code, pre { background: #f6f8fa; padding: 0.1em 0.3em; } pre { padding: 0.6em; overflow-x: auto; }
.meta { color: #555; font-size: 0.9em; }
.howto { background: #f6f8fa; border-left: 4px solid #1f4e79; padding: 0.4em 1em; }
.howto li { margin: 0.2em 0; } td.gloss { text-align: left; max-width: 40em; }
video { max-width: 100%; border: 1px solid #ddd; }
.bad { color: #cf222e; font-weight: bold; }
"""


def format_value(value: Any, digits: int = 2) -> str:
    """How a value from ``results.json`` appears in a table cell."""
    if value is None:
        return _MISSING
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        text = f"{value:.{digits}f}"
        return text[1:] if text.startswith("-") and float(text) == 0.0 else text  # not "-0"
    return str(value)


def format_duration(seconds: float | None) -> str:
    """A duration in the unit a person reads best: ``268 ms``, ``1.5 s``, ``850 µs``."""
    if seconds is None:
        return _MISSING
    a = abs(seconds)
    if a >= 10.0:
        return f"{seconds:.1f} s"
    if a >= 1.0:
        return f"{seconds:.2f} s"
    if a >= 1e-3 or a == 0.0:
        ms = seconds * 1e3
        return f"{ms:.0f} ms" if abs(ms) >= 10 else f"{ms:.1f} ms"
    return f"{seconds * 1e6:.0f} µs"


def format_size(size: int) -> str:
    """A file size: ``812 kB``, ``3.4 MB`` (powers of 1000)."""
    if size >= 1_000_000:
        return f"{size / 1e6:.1f} MB"
    if size >= 1_000:
        return f"{size / 1e3:.0f} kB"
    return f"{size} B"


def lookup(results: Mapping[str, Any] | Sequence[Any], key: str) -> Any:
    """The value at a dotted ``key`` (list positions as integers): ``"a.0.b"``."""
    node: Any = results
    for part in key.split("."):
        node = node[int(part)] if isinstance(node, list) else node[part]
    return node


def provenance(argv: Sequence[str] | None = None) -> dict[str, Any]:
    """Command line, package versions and time, for ``results.json``."""
    versions = {"handyman": __version__, "python": platform.python_version()}
    for name in ("numpy", "matplotlib", "mujoco", "scipy", "numba"):
        mod = sys.modules.get(name)
        if mod is None:
            try:
                mod = __import__(name)
            except ImportError:
                continue
        versions[name] = str(getattr(mod, "__version__", "?"))
    return {
        "command": " ".join(["handyman", *(argv if argv is not None else sys.argv[1:])]),
        "versions": versions,
        "platform": platform.platform(),
        "created": datetime.now(UTC).isoformat(timespec="seconds"),
    }


def write_json(path: Path, results: Mapping[str, Any]) -> None:
    """Write ``results`` as indented JSON (NaN is not JSON: it is refused)."""
    path.write_text(json.dumps(results, indent=1, allow_nan=False) + "\n", encoding="utf-8")


# -- HTML --------------------------------------------------------------------------------


@dataclass
class Page:
    """An HTML page whose numbers are looked up in ``results``.

    Attributes:
        title: the page title.
        results: the ``results.json`` content.
    """

    title: str
    results: Mapping[str, Any]
    _parts: list[str] = field(default_factory=list)

    def heading(self, text: str, level: int = 2, anchor: str | None = None) -> None:
        """A section heading."""
        ident = f' id="{html.escape(anchor)}"' if anchor else ""
        self._parts.append(f"<h{level}{ident}>{html.escape(text)}</h{level}>")

    def para(self, text: str, cls: str | None = None) -> None:
        """A paragraph of plain text."""
        c = f' class="{cls}"' if cls else ""
        self._parts.append(f"<p{c}>{html.escape(text)}</p>")

    def code(self, text: str) -> None:
        """A preformatted block (commands)."""
        self._parts.append(f"<pre><code>{html.escape(text)}</code></pre>")

    def raw(self, markup: str) -> None:
        """Markup built by the caller (already escaped)."""
        self._parts.append(markup)

    def cell(self, key: str, digits: int = 2, cls: str | None = None) -> str:
        """A ``<td>`` holding ``results[key]``, formatted with :func:`format_value`."""
        value = lookup(self.results, key)
        text = format_value(value, digits)
        klass = f' class="{cls}"' if cls else (' class="text"' if isinstance(value, str) else "")
        return (
            f'<td data-key="{html.escape(key)}" data-digits="{digits}"{klass}>'
            f"{html.escape(text)}</td>"
        )

    def table(self, header: Sequence[str], rows: Sequence[Sequence[str]]) -> None:
        """A table; each row is a label (first, plain text) followed by cells from
        :meth:`cell`."""
        head = "".join(f"<th>{html.escape(h)}</th>" for h in header)
        body = []
        for row in rows:
            label, *cells = row
            body.append(f'<tr><th scope="row">{html.escape(label)}</th>{"".join(cells)}</tr>')
        self._parts.append(
            f"<table><thead><tr>{head}</tr></thead><tbody>{''.join(body)}</tbody></table>"
        )

    def figure(self, src: str, caption: str, alt: str | None = None) -> None:
        """An image in the report folder, referenced relatively."""
        self._parts.append(
            f'<figure><img src="{html.escape(src)}" alt="{html.escape(alt or caption)}">'
            f"<figcaption>{html.escape(caption)}</figcaption></figure>"
        )

    def figures(self, items: Sequence[tuple[str, str]]) -> None:
        """Images side by side: (src, caption) pairs."""
        cells = "".join(
            f'<figure><img src="{html.escape(src)}" alt="{html.escape(caption)}">'
            f"<figcaption>{html.escape(caption)}</figcaption></figure>"
            for src, caption in items
        )
        self._parts.append(f'<div class="row">{cells}</div>')

    def render(self) -> str:
        """The whole document."""
        return (
            '<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8">'
            f"<title>{html.escape(self.title)}</title><style>{_CSS}</style></head><body>"
            f"<h1>{html.escape(self.title)}</h1>" + "\n".join(self._parts) + "</body></html>\n"
        )


def _provenance_table(page: Page, *extra: list[str]) -> None:
    """The command, time, platform and versions a report was made with (``extra`` rows
    go after the platform)."""
    page.table(
        ["item", "value"],
        [
            ["command", page.cell("provenance.command")],
            ["created", page.cell("provenance.created")],
            ["platform", page.cell("provenance.platform")],
            *extra,
            *[
                [k, page.cell(f"provenance.versions.{k}")]
                for k in page.results["provenance"]["versions"]
            ],
        ],
    )


def _subject_phrase(cfg: Mapping[str, Any]) -> str:
    """``held-out subjects 4, 5`` (the set's name and its members)."""
    name = cfg.get("subject_set") or "given"
    return f"{name} subjects {', '.join(map(str, cfg['subjects']))}"
