"""A self-contained HTML report: sections of text, tables and PNG figures embedded as base64 data URIs."""

from __future__ import annotations

import base64
import html
from dataclasses import dataclass, field
from pathlib import Path
from typing import NamedTuple

from synergrasp.atomic import atomic_open

_STYLE = """
body { font-family: -apple-system, 'Segoe UI', Helvetica, Arial, sans-serif; max-width: 1100px; margin: 2em auto;
       color: #222; line-height: 1.45; padding: 0 1em; }
h1 { font-size: 1.7em; margin-bottom: 0.2em; } h2 { border-bottom: 1px solid #ddd; padding-bottom: 0.2em; margin-top: 1.6em; }
table { border-collapse: collapse; margin: 0.8em 0; } th, td { border: 1px solid #ccc; padding: 0.3em 0.7em; text-align: left; }
th { background: #f3f5f8; } caption { caption-side: top; text-align: left; color: #555; font-size: 0.95em;
  padding-bottom: 0.3em; max-width: 1000px; } .figures { display: flex; flex-wrap: wrap; gap: 1em; }
figure { margin: 0; } figure img { max-width: 100%; border: 1px solid #e2e2e2; }
figcaption { font-size: 0.9em; color: #555; max-width: 520px; } .note { color: #555; font-size: 0.95em; }
"""


class Table(NamedTuple):
    """A table: column headers (units in brackets), rows of cells, and a caption saying what it shows."""

    header: list[str]
    rows: list[list[object]]
    caption: str = ""


@dataclass
class Section:
    """One report section: a title, paragraphs, tables (:class:`Table`, or (header, rows)) and figures (PNG path,
    caption, width px)."""

    title: str
    paragraphs: list[str] = field(default_factory=list)
    tables: list[Table | tuple[list[str], list[list[object]]]] = field(default_factory=list)
    figures: list[tuple[Path, str, int]] = field(default_factory=list)


def _figure(path: Path, caption: str, width: int) -> str:
    data = base64.b64encode(Path(path).read_bytes()).decode("ascii")
    return (
        f'<figure style="width:{width}px"><img alt="{html.escape(caption)}" src="data:image/png;base64,{data}">'
        f"<figcaption>{html.escape(caption)}</figcaption></figure>"
    )


def _table(header: list[str], rows: list[list[object]], caption: str = "") -> str:
    title = f"<caption>{html.escape(caption)}</caption>" if caption else ""
    head = "".join(f"<th>{html.escape(str(h))}</th>" for h in header)
    body = "".join("<tr>" + "".join(f"<td>{html.escape(str(c))}</td>" for c in row) + "</tr>" for row in rows)
    return f"<table>{title}<thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


def write_report(path: str | Path, title: str, subtitle: str, sections: list[Section]) -> Path:
    """Write the report atomically to ``path`` and return it. Paragraph text is escaped (plain text, not HTML)."""
    parts = [f"<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'><title>{html.escape(title)}</title>",
             f"<style>{_STYLE}</style></head><body><h1>{html.escape(title)}</h1>",
             f"<p class='note'>{html.escape(subtitle)}</p>"]
    for section in sections:
        parts.append(f"<h2>{html.escape(section.title)}</h2>")
        parts.extend(f"<p>{html.escape(p)}</p>" for p in section.paragraphs)
        parts.extend(_table(*Table(*table)) for table in section.tables)
        if section.figures:
            parts.append("<div class='figures'>" + "".join(_figure(*f) for f in section.figures) + "</div>")
    parts.append("</body></html>\n")
    path = Path(path)
    with atomic_open(path, "w") as handle:
        handle.write("".join(parts))
    return path
