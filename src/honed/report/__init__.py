"""HTML reports built from results' ``to_dict()``.

A report is a list of :class:`Section` objects, each holding blocks (:class:`Text`,
:class:`Table`, :class:`Figure`, :class:`Pre`, :class:`KeyValues`).  Each analysis area adds
its sections; :func:`render_report` turns them into one self-contained page (inline SVG, inline
CSS, no network) whose bytes are the same for the same input.
"""

from honed.report.figures import figure_to_svg, new_figure
from honed.report.html import (
    Block,
    Figure,
    KeyValues,
    Pre,
    Section,
    Table,
    Text,
    render_report,
    write_report,
)

__all__ = [
    "Block",
    "Figure",
    "KeyValues",
    "Pre",
    "Section",
    "Table",
    "Text",
    "figure_to_svg",
    "new_figure",
    "render_report",
    "write_report",
]
