"""Matplotlib figures rendered to deterministic inline SVG."""

from __future__ import annotations

import hashlib
import io
import re
from typing import Any

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.figure import Figure as MplFigure  # noqa: E402

__all__ = ["figure_to_svg", "new_figure"]

_STYLE: Any = {
    "svg.hashsalt": "honed",
    "svg.fonttype": "none",
    "font.size": 9.0,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "figure.dpi": 100,
}


def new_figure(
    ncols: int = 1, nrows: int = 1, *, width: float = 6.4, height: float = 3.6
) -> tuple[MplFigure, Any]:
    """Return ``(figure, axes)`` in the report's style (no global pyplot state kept)."""
    with plt.rc_context(_STYLE):
        fig = MplFigure(figsize=(width, height), layout="constrained")
        axes = fig.subplots(nrows, ncols, squeeze=True)
    return fig, axes


def figure_to_svg(fig: MplFigure) -> str:
    """Render ``fig`` as an SVG fragment with no date and no random ids."""
    buffer = io.StringIO()
    with plt.rc_context(_STYLE):
        fig.savefig(buffer, format="svg", metadata={"Date": None, "Creator": None})
    svg = buffer.getvalue()
    start = svg.find("<svg")
    svg = svg[start:] if start >= 0 else svg
    # Fixed-size figures scale with the page: keep the viewBox, drop absolute sizes.
    svg = re.sub(r'(<svg[^>]*?) width="[^"]*" height="[^"]*"', r"\1", svg, count=1)
    return _scope_ids(svg)


def _scope_ids(svg: str) -> str:
    """Prefix every id (and each reference to it) with a hash of the figure.

    Matplotlib numbers its element ids per figure (``figure_1``, ``axes_1``, clip paths), so
    several inline figures in one page would repeat them; the prefix makes them unique while
    keeping the output deterministic.
    """
    prefix = "f" + hashlib.sha1(svg.encode("utf-8")).hexdigest()[:10] + "-"
    svg = re.sub(r'\bid="([^"]+)"', lambda m: f'id="{prefix}{m.group(1)}"', svg)
    svg = re.sub(r'(href)="#([^"]+)"', lambda m: f'{m.group(1)}="#{prefix}{m.group(2)}"', svg)
    return re.sub(r"url\(#([^)]+)\)", lambda m: f"url(#{prefix}{m.group(1)})", svg)
