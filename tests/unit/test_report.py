"""The HTML report: self-contained, escaped, deterministic, written atomically."""

from __future__ import annotations

import re
from pathlib import Path

from honed.report import (
    Figure,
    KeyValues,
    Pre,
    Section,
    Table,
    Text,
    figure_to_svg,
    new_figure,
    render_report,
    write_report,
)
from honed.report.html import format_value


def _sections() -> list[Section]:
    fig, ax = new_figure()
    ax.plot([0, 1, 2], [0, 1, 4], marker="o")
    ax.set_xlabel("x [mm]")
    return [
        Section(
            "Probe <calibration>",
            [
                Text("a < b & c"),
                Pre("summary\n  line"),
                Table(["term", "value"], [["a", 1.23456789], ["b", None]], caption="coefs"),
                KeyValues({"rank": 6, "ok": True}),
                Figure(figure_to_svg(fig), caption="quadratic"),
            ],
        ),
        Section("Sub part", [Text("x")], level=3, anchor="custom"),
    ]


def test_report_is_self_contained_and_escaped() -> None:
    html = render_report("T & T", _sections(), subtitle="sub")
    assert html.startswith("<!DOCTYPE html>")
    assert "T &amp; T" in html
    assert "a &lt; b &amp; c" in html
    assert 'id="probe-calibration"' in html
    assert 'id="custom"' in html
    assert "<svg" in html and "1.23457" in html and "—" in html
    # No external resources: no links to other hosts, no scripts or stylesheets loaded from files.
    assert not re.search(r"(src|href)=\"(https?:)?//", html)
    assert "<script" not in html


def test_report_is_deterministic() -> None:
    assert render_report("T", _sections()) == render_report("T", _sections())


def test_svg_has_no_date_and_no_fixed_size() -> None:
    fig, ax = new_figure()
    ax.plot([0, 1], [1, 0])
    svg = figure_to_svg(fig)
    assert svg.startswith("<svg")
    assert "<dc:date>" not in svg
    assert re.match(r'<svg[^>]*viewBox="', svg)
    assert not re.match(r'<svg[^>]* width="', svg)


def test_write_report_atomic(tmp_path: Path) -> None:
    path = write_report(tmp_path / "out" / "r.html", "T", _sections())
    assert path.read_text(encoding="utf-8").startswith("<!DOCTYPE html>")
    assert [p.name for p in path.parent.iterdir()] == ["r.html"]


def test_format_value() -> None:
    assert format_value(None) == "—"
    assert format_value(float("nan")) == "—"
    assert format_value(True) == "yes"
    assert format_value(3) == "3"
    assert format_value(0.000123456789, 3) == "0.000123"
    assert format_value("x") == "x"


def test_written_files_are_readable_by_others(tmp_path: Path) -> None:
    import os
    import stat

    old = os.umask(0o022)
    try:
        path = write_report(tmp_path / "r.html", "T", [Section("S", [Text("t")])])
    finally:
        os.umask(old)
    assert stat.S_IMODE(path.stat().st_mode) == 0o644


def test_ids_are_unique_across_figures_and_references_resolve() -> None:
    svgs = []
    for k in (1, 2):
        fig, ax = new_figure()
        ax.plot([0, 1, 2], [0, k, 4], marker="o")
        svgs.append(figure_to_svg(fig))
    html = render_report("T", [Section("S", [Figure(svgs[0]), Figure(svgs[1])])])
    ids = re.findall(r'\bid="([^"]+)"', html)
    assert len(ids) == len(set(ids))
    for ref in re.findall(r'href="#([^"]+)"', html) + re.findall(r"url\(#([^)]+)\)", html):
        assert ref in ids
