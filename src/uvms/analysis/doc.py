"""A tiny document model rendered both as Markdown and as one self-contained HTML page.

The reproduction report is built once as a list of blocks (headings, paragraphs, bullet
lists, tables, figures) and rendered twice, so the Markdown and HTML versions always say
the same thing.  Inline markup is limited to ``**bold**`` and ```code```.  In HTML,
figures are embedded as base64 ``data:`` URIs, so the page has no external resource.
"""

from __future__ import annotations

import base64
import html
import os
import re
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

_BOLD = re.compile(r"\*\*(.+?)\*\*")
_CODE = re.compile(r"`([^`]+)`")

_CSS = """
body { font-family: system-ui, sans-serif; max-width: 70em; margin: 2em auto; padding: 0 1em;
       line-height: 1.45; color: #222; }
table { border-collapse: collapse; margin: 0.8em 0; font-size: 0.9em; }
th, td { border: 1px solid #bbb; padding: 0.25em 0.6em; text-align: right; }
th:first-child, td:first-child { text-align: left; }
th { background: #eee; }
code { background: #f3f3f3; padding: 0 0.2em; }
figure { margin: 1em 0; } figure img { max-width: 100%; border: 1px solid #ddd; }
figcaption { font-size: 0.9em; color: #555; }
.verdict { font-weight: bold; }
"""


def _inline_html(text: str) -> str:
    out = html.escape(text, quote=False)
    out = _CODE.sub(lambda m: f"<code>{m.group(1)}</code>", out)
    return _BOLD.sub(lambda m: f"<strong>{m.group(1)}</strong>", out)


_HEADING = re.compile(r"^(#{1,6})\s+(.*)$")


def _shift_heading(line: str, shift: int) -> str:
    m = _HEADING.match(line)
    if not m or not shift:
        return line
    return "#" * min(6, len(m.group(1)) + shift) + " " + m.group(2)


def _split_row(line: str) -> list[str]:
    body = line.strip()
    body = body[1:] if body.startswith("|") else body
    body = body[:-1] if body.endswith("|") and not body.endswith("\\|") else body
    return [c.strip().replace("\\|", "|") for c in re.split(r"(?<!\\)\|", body)]


def markdown_to_html(text: str, shift: int = 0) -> str:
    """Convert the small Markdown subset described in :meth:`Document.markdown` to HTML.

    Parameters
    ----------
    text : str
        Markdown source.
    shift : int
        Levels added to every heading.

    Returns
    -------
    str
    """
    out: list[str] = []
    lines = text.splitlines()
    i = 0
    para: list[str] = []

    def flush() -> None:
        if para:
            out.append(f"<p>{_inline_html(' '.join(para))}</p>")
            para.clear()

    while i < len(lines):
        line = lines[i]
        stripped = line.strip()
        if stripped.startswith("```"):
            flush()
            j = i + 1
            while j < len(lines) and not lines[j].strip().startswith("```"):
                j += 1
            out.append("<pre><code>" + html.escape("\n".join(lines[i + 1 : j])) + "</code></pre>")
            i = j + 1
            continue
        m = _HEADING.match(stripped)
        if m:
            flush()
            level = min(6, len(m.group(1)) + shift)
            out.append(f"<h{level}>{_inline_html(m.group(2))}</h{level}>")
        elif stripped.startswith("|"):
            flush()
            rows = []
            while i < len(lines) and lines[i].strip().startswith("|"):
                rows.append(_split_row(lines[i]))
                i += 1
            body = [r for r in rows[1:] if not all(set(c) <= set("-: ") for c in r)]
            out.append(
                "<table><thead><tr>"
                + "".join(f"<th>{_inline_html(c)}</th>" for c in rows[0])
                + "</tr></thead><tbody>"
                + "".join("<tr>" + "".join(f"<td>{_inline_html(c)}</td>" for c in r) + "</tr>" for r in body)
                + "</tbody></table>"
            )
            continue
        elif re.match(r"^([-*]|\d+\.)\s+", stripped):
            flush()
            items: list[str] = []
            while i < len(lines) and lines[i].strip():
                cur = lines[i].strip()
                if re.match(r"^([-*]|\d+\.)\s+", cur):
                    items.append(re.sub(r"^([-*]|\d+\.)\s+", "", cur))
                else:  # continuation of the previous item
                    items[-1] += " " + cur
                i += 1
            out.append("<ul>" + "".join(f"<li>{_inline_html(it)}</li>" for it in items) + "</ul>")
            continue
        elif not stripped:
            flush()
        else:
            para.append(stripped)
        i += 1
    flush()
    return "\n".join(out)


def _md_cell(text: object) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


@dataclass
class Document:
    """An ordered list of blocks with Markdown and HTML renderers.

    Parameters
    ----------
    title : str
        The document's title (first heading, HTML ``<title>``).
    blocks : list of (str, object), optional
        Initial blocks ``(kind, data)``; normally built with the methods below.
    """

    title: str
    blocks: list[tuple[str, Any]] = field(default_factory=list)  # data's shape depends on the kind

    def heading(self, text: str, level: int = 2) -> None:
        """Append a heading of ``level`` (2 = section)."""
        self.blocks.append(("heading", (level, text)))

    def para(self, text: str) -> None:
        """Append a paragraph."""
        self.blocks.append(("para", text))

    def bullets(self, items: list[str]) -> None:
        """Append a bullet list."""
        if items:
            self.blocks.append(("bullets", list(items)))

    def table(self, header: Sequence[str], rows: Sequence[Sequence[object]]) -> None:
        """Append a table (cells are converted with ``str``)."""
        self.blocks.append(("table", (list(header), [list(r) for r in rows])))

    def markdown(self, text: str, shift: int = 0) -> None:
        """Append Markdown text as is (headings moved ``shift`` levels down).

        The HTML renderer understands the subset used in this project's docs: ATX
        headings, paragraphs, ``-``/``*`` bullet lists, pipe tables, fenced code blocks
        and inline ``**bold**``/```code```.

        Parameters
        ----------
        text : str
            Markdown source.
        shift : int
            Levels added to every heading, so a document's ``#`` nests under a section.
        """
        self.blocks.append(("markdown", (text, shift)))

    def figure(self, path: str | os.PathLike[str], caption: str) -> None:
        """Append a PNG figure read from ``path`` when rendering."""
        self.blocks.append(("figure", (Path(path), caption)))

    def to_markdown(self, base: str | os.PathLike[str]) -> str:
        """Render as Markdown; figure paths are written relative to ``base``.

        Parameters
        ----------
        base : path-like
            Folder the Markdown file will be written to.

        Returns
        -------
        str
        """
        base = Path(base)
        out = [f"# {self.title}", ""]
        for kind, data in self.blocks:
            if kind == "heading":
                level, text = data
                out += ["#" * level + " " + text, ""]
            elif kind == "para":
                out += [str(data), ""]
            elif kind == "bullets":
                out += [f"- {item}" for item in data] + [""]
            elif kind == "table":
                header, rows = data
                out.append("| " + " | ".join(_md_cell(h) for h in header) + " |")
                out.append("|" + "|".join("---" for _ in header) + "|")
                out += ["| " + " | ".join(_md_cell(c) for c in r) + " |" for r in rows]
                out.append("")
            elif kind == "markdown":
                text, shift = data
                out += [_shift_heading(line, shift) for line in text.splitlines()] + [""]
            elif kind == "figure":
                path, caption = data
                rel = os.path.relpath(path, base).replace(os.sep, "/")
                out += [f"![{caption}]({rel})", "", f"*{caption}*", ""]
        return "\n".join(out).rstrip() + "\n"

    def to_html(self) -> str:
        """Render as one self-contained HTML page (figures inlined as base64 PNG).

        Returns
        -------
        str
        """
        out = [
            "<!DOCTYPE html>",
            '<html lang="en"><head><meta charset="utf-8">',
            f"<title>{html.escape(self.title)}</title>",
            f"<style>{_CSS}</style>",
            "</head><body>",
            f"<h1>{_inline_html(self.title)}</h1>",
        ]
        for kind, data in self.blocks:
            if kind == "heading":
                level, text = data
                out.append(f"<h{level}>{_inline_html(text)}</h{level}>")
            elif kind == "para":
                out.append(f"<p>{_inline_html(str(data))}</p>")
            elif kind == "bullets":
                out.append("<ul>" + "".join(f"<li>{_inline_html(i)}</li>" for i in data) + "</ul>")
            elif kind == "table":
                header, rows = data
                out.append(
                    "<table><thead><tr>"
                    + "".join(f"<th>{_inline_html(str(h))}</th>" for h in header)
                    + "</tr></thead><tbody>"
                )
                for r in rows:
                    out.append("<tr>" + "".join(f"<td>{_inline_html(str(c))}</td>" for c in r) + "</tr>")
                out.append("</tbody></table>")
            elif kind == "markdown":
                out.append(markdown_to_html(*data))
            elif kind == "figure":
                path, caption = data
                b64 = base64.b64encode(Path(path).read_bytes()).decode("ascii")
                out.append(
                    f'<figure><img alt="{html.escape(caption)}" '
                    f'src="data:image/png;base64,{b64}">'
                    f"<figcaption>{_inline_html(caption)}</figcaption></figure>"
                )
        out.append("</body></html>")
        return "\n".join(out) + "\n"
