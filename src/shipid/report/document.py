"""A report written once as Markdown and rendered to a self-contained HTML page.

Figures are referenced by relative paths in the Markdown; the HTML embeds them as data URIs, so
``report.html`` opens offline with nothing beside it.
"""

from __future__ import annotations

import base64
import html
import mimetypes
import re
from dataclasses import dataclass, field
from pathlib import Path

import markdown
import pandas as pd

_STYLE = """
body { font-family: system-ui, sans-serif; max-width: 72rem; margin: 2rem auto; padding: 0 1rem;
       line-height: 1.45; color: #222; }
table { border-collapse: collapse; margin: 1rem 0; font-size: 0.9rem; }
th, td { border: 1px solid #ccc; padding: 0.25rem 0.5rem; text-align: right; }
th:first-child, td:first-child { text-align: left; }
thead { background: #f2f2f2; }
img { max-width: 100%; }
code { background: #f5f5f5; padding: 0 0.2rem; }
"""
_IMAGE_SOURCE = re.compile(r'<img([^>]*?) src="([^"]+)"')


@dataclass
class Document:
    """Markdown blocks in order; see :meth:`markdown` and :meth:`html`."""

    title: str
    blocks: list[str] = field(default_factory=list)

    def heading(self, text: str, level: int = 2) -> None:
        self.blocks.append(f"{'#' * level} {text}")

    def paragraph(self, text: str) -> None:
        self.blocks.append(text.strip())

    def table(self, frame: pd.DataFrame, floatfmt: str = ".4g") -> None:
        """A DataFrame as a Markdown table (index dropped); text cells are kept as written."""
        self.blocks.append(markdown_table(frame, floatfmt))

    def figure(self, path: str, caption: str) -> None:
        """An image at ``path`` relative to the report, with a caption below it."""
        self.blocks.append(f"![{caption}]({path})\n\n*{caption}*")

    def markdown(self) -> str:
        return f"# {self.title}\n\n" + "\n\n".join(self.blocks) + "\n"

    def html(self, base: Path) -> str:
        """A standalone HTML page; images are read from ``base`` and embedded."""
        body = markdown.markdown(self.markdown(), extensions=["tables"])
        body = _IMAGE_SOURCE.sub(
            lambda m: f'<img{m.group(1)} src="{_data_uri(base / m.group(2))}"', body
        )
        return (
            f'<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8">'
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


def _data_uri(path: Path) -> str:
    kind = mimetypes.guess_type(path.name)[0] or "application/octet-stream"
    return f"data:{kind};base64,{base64.b64encode(path.read_bytes()).decode('ascii')}"
