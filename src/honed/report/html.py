"""Self-contained HTML report: sections of blocks rendered by one jinja2 template."""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import jinja2
from markupsafe import Markup

import honed
from honed.io.atomic import open_atomic

__all__ = [
    "Block",
    "Figure",
    "KeyValues",
    "Pre",
    "Section",
    "Table",
    "Text",
    "format_value",
    "render_report",
    "write_report",
]


def format_value(value: Any, digits: int = 6) -> str:
    """Format a number with ``digits`` significant digits; other values with ``str``."""
    if value is None:
        return "—"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if not math.isfinite(value):
            return "—"
        return f"{value:.{digits}g}"
    return str(value)


@dataclass(frozen=True)
class Text:
    """A paragraph of plain text (escaped)."""

    text: str
    kind: str = field(default="text", init=False)


@dataclass(frozen=True)
class Pre:
    """Preformatted text, e.g. a result's ``summary()``."""

    text: str
    kind: str = field(default="pre", init=False)


@dataclass(frozen=True)
class Table:
    """A table: column headers and rows of values (numbers are formatted)."""

    columns: Sequence[str]
    rows: Sequence[Sequence[Any]]
    caption: str = ""
    digits: int = 6
    kind: str = field(default="table", init=False)

    def formatted_rows(self) -> list[list[str]]:
        return [[format_value(v, self.digits) for v in row] for row in self.rows]


@dataclass(frozen=True)
class KeyValues:
    """A two-column table of named values."""

    items: Mapping[str, Any]
    caption: str = ""
    digits: int = 6
    kind: str = field(default="keyvalues", init=False)

    def formatted_items(self) -> list[tuple[str, str]]:
        return [(k, format_value(v, self.digits)) for k, v in self.items.items()]


@dataclass(frozen=True)
class Figure:
    """An inline SVG figure (from :func:`honed.report.figure_to_svg`) with a caption."""

    svg: str
    caption: str = ""
    kind: str = field(default="figure", init=False)

    def markup(self) -> Markup:
        return Markup(self.svg)


Block = Text | Pre | Table | KeyValues | Figure


@dataclass(frozen=True)
class Section:
    """A titled part of a report; ``level`` 2 for an area, 3 for a sub-part."""

    title: str
    blocks: Sequence[Block] = ()
    anchor: str = ""
    level: int = 2

    @property
    def id(self) -> str:
        if self.anchor:
            return self.anchor
        slug = "".join(c.lower() if c.isalnum() else "-" for c in self.title)
        return "-".join(part for part in slug.split("-") if part)


_ENV = jinja2.Environment(
    loader=jinja2.PackageLoader("honed.report", "templates"),
    autoescape=jinja2.select_autoescape(["html", "j2"]),
    undefined=jinja2.StrictUndefined,
    trim_blocks=True,
    lstrip_blocks=True,
)


def render_report(
    title: str, sections: Sequence[Section], *, subtitle: str = "", footer: str = ""
) -> str:
    """Render ``sections`` into one self-contained HTML page (no external resources)."""
    template = _ENV.get_template("report.html.j2")
    return template.render(
        title=title,
        subtitle=subtitle,
        footer=footer,
        sections=list(sections),
        version=honed.__version__,
    )


def write_report(
    path: str | os.PathLike[str],
    title: str,
    sections: Sequence[Section],
    *,
    subtitle: str = "",
    footer: str = "",
) -> Path:
    """Render and write the report atomically (temporary file, then rename)."""
    target = Path(path)
    html = render_report(title, sections, subtitle=subtitle, footer=footer)
    with open_atomic(target) as handle:
        handle.write(html)
    return target
