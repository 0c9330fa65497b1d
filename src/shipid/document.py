"""A report written once as Markdown and rendered to a self-contained HTML page.

Tables and figures are numbered in order of appearance and titled.  Figures are referenced by
relative paths in the Markdown; the HTML embeds them as data URIs, so ``report.html`` opens
offline with nothing beside it.  Wide tables scroll sideways inside their own box, so that the
page itself never grows wider than the window.
"""

from __future__ import annotations

import base64
import html
import math
import mimetypes
import re
from dataclasses import dataclass, field
from pathlib import Path

import markdown
import pandas as pd

_STYLE = """
body { font-family: system-ui, sans-serif; max-width: 72rem; margin: 2rem auto; padding: 0 1rem;
       line-height: 1.45; color: #222; overflow-wrap: break-word; }
.scroll { overflow-x: auto; max-width: 100%; margin: 0.5rem 0 1rem; }
table { border-collapse: collapse; font-size: 0.9rem; }
th, td { border: 1px solid #ccc; padding: 0.25rem 0.5rem; text-align: right; }
td { white-space: nowrap; }
th:first-child, td:first-child { text-align: left; }
thead { background: #f2f2f2; }
img { max-width: 100%; height: auto; }
pre { overflow-x: auto; }
code { background: #f5f5f5; padding: 0 0.2rem; }
"""
_IMAGE_SOURCE = re.compile(r'<img([^>]*?) src="([^"]+)"')


@dataclass
class Document:
    """Markdown blocks in order; see :meth:`markdown` and :meth:`html`."""

    title: str
    blocks: list[str] = field(default_factory=list)
    tables: int = 0
    figures: int = 0

    def heading(self, text: str, level: int = 2) -> None:
        self.blocks.append(f"{'#' * level} {text}")

    def paragraph(self, text: str) -> None:
        self.blocks.append(text.strip())

    def table(self, frame: pd.DataFrame, title: str, floatfmt: str = ".4g") -> int:
        """A DataFrame as a Markdown table (index dropped) under the bold line ``Table n:
        title``; text cells are kept as written.  Returns n."""
        self.tables += 1
        self.blocks.append(f"**Table {self.tables}: {title}**")
        self.blocks.append(markdown_table(frame, floatfmt))
        return self.tables

    def figure(self, path: str, caption: str) -> int:
        """An image at ``path`` relative to the report, captioned ``Figure n: caption`` below
        it.  Returns n."""
        self.figures += 1
        text = f"Figure {self.figures}: {caption}"
        self.blocks.append(f"![{text}]({path})\n\n*{text}*")
        return self.figures

    def markdown(self) -> str:
        return f"# {self.title}\n\n" + "\n\n".join(self.blocks) + "\n"

    def html(self, base: Path) -> str:
        """A standalone HTML page; images are read from ``base`` and embedded."""
        body = markdown.markdown(self.markdown(), extensions=["tables"])
        body = _IMAGE_SOURCE.sub(
            lambda m: f'<img{m.group(1)} src="{_data_uri(base / m.group(2))}"', body
        )
        body = body.replace("<table>", '<div class="scroll"><table>').replace(
            "</table>", "</table></div>"
        )
        return (
            f'<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8">'
            '<meta name="viewport" content="width=device-width, initial-scale=1">'
            f"<title>{html.escape(self.title)}</title><style>{_STYLE}</style></head>"
            f"<body>\n{body}\n</body></html>\n"
        )


def markdown_table(frame: pd.DataFrame, floatfmt: str = ".4g") -> str:
    """Markdown for a DataFrame: numeric columns formatted with ``floatfmt``, text as written;
    the first column aligned left, the others right."""
    cells = frame.copy()
    for column in cells.columns:
        if pd.api.types.is_float_dtype(cells[column]):
            cells[column] = [format(v, floatfmt) for v in cells[column]]
    alignment = ["left"] + ["right"] * (len(cells.columns) - 1)
    return cells.astype(str).to_markdown(index=False, disable_numparse=True, colalign=alignment)


def fixed(value: float | None, decimals: int) -> str:
    """A number for a table column with ``decimals`` decimals, so that one column reads in one
    format: "—" for None or NaN, and "< 0.01" (for 2 decimals) for a non-zero value too small
    to show, rather than a row of zeros or the digits of floating-point noise."""
    if value is None or not math.isfinite(value):
        return "—"
    floor = 10.0**-decimals
    if value != 0 and abs(value) < 0.5 * floor:
        return f"< {floor:.{decimals}f}" if decimals else "< 1"
    return f"{value:.{decimals}f}"


def _data_uri(path: Path) -> str:
    kind = mimetypes.guess_type(path.name)[0] or "application/octet-stream"
    return f"data:{kind};base64,{base64.b64encode(path.read_bytes()).decode('ascii')}"
