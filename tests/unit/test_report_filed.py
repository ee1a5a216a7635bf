"""Reports people file (issue 11 item 7): header block, verdict, numbers, CSV links, layout."""

from __future__ import annotations

import re
import shutil
import subprocess
import urllib.parse
from collections.abc import Callable, Sequence
from pathlib import Path

import pytest

from honed.report.html import (
    KeyValues,
    Pre,
    ReportHeader,
    Section,
    Table,
    file_sha256,
    format_value,
    render_report,
)


def test_numbers_for_people() -> None:
    table = Table(
        ["source", "SS", "df", "p"],
        [["pure error", 0.0675, 3.0, 3.2e-9], ["difference", -1.3877787807814457e-17, 7.0, 0.0755]],
    )
    rows = table.formatted_rows()
    assert rows[0] == ["pure error", "0.0675", "3", "< 0.0001"]
    # floating-point noise next to values of its row is 0; df as an integer; p to 4 digits
    noisy = Table(["what", "paper", "honed", "diff"], [["SS", 0.0675, 0.0675, -1.38778e-17]])
    assert noisy.formatted_rows()[0][3] == "0"
    assert rows[1][2:] == ["7", "0.0755"]
    # a tiny value that is the point of its row stays (a known-answer deviation)
    assert Table(["f", "dev"], [["plane", 1.1e-14]]).formatted_rows()[0][1] == "1.1e-14"
    assert format_value(2_000_000.0) == "2000000" and format_value(None) == "—"


def test_every_table_has_a_csv_download_with_full_precision() -> None:
    html = render_report(
        "t",
        [
            Section(
                "S",
                [
                    Table(["a", "b"], [[1, 0.1234567891234]], caption="Coefficients"),
                    KeyValues({"R²": 0.5}),
                ],
            )
        ],
    )
    links = re.findall(
        r'<a class="csv" download="([^"]+)" href="data:text/csv;charset=utf-8,([^"]+)"', html
    )
    assert [name for name, _ in links] == ["coefficients.csv", "values.csv"]
    assert urllib.parse.unquote(links[0][1]) == "a,b\n1,0.1234567891234\n"


def test_the_header_block_and_verdict(tmp_path: Path) -> None:
    data = tmp_path / "runs.csv"
    data.write_text("v,y\n1,2\n")
    header = ReportHeader.now(
        inputs=[data, tmp_path],
        meta={"probe": "PLT-B", "operator": "<AS>"},
        verdict="fail: facet 2 34.1° > 30°",
    )
    html = render_report("t", [Section("S", [Pre("x")])], header=header)
    assert re.search(r'<time datetime="\d{4}-\d\d-\d\dT\d\d:\d\d:\d\d[+-]\d\d:\d\d">', html)
    assert f"SHA-256 {file_sha256(data)}" in html and "(folder)" in html
    assert "<dt>operator</dt><dd>&lt;AS&gt;</dd>" in html  # escaped
    assert '<p class="verdict fail">Verdict: fail: facet 2 34.1° &gt; 30°</p>' in html
    assert "Created" not in render_report("t", [Section("S", [Pre("x")])])  # no header: same bytes


def test_cli_reports_carry_inputs_meta_and_verdict(
    sim: Path, tmp_path: Path, run: Callable[[Sequence[str]], tuple[int, str, str]]
) -> None:
    report = tmp_path / "cal.html"
    meas, art = str(sim / "measurements.csv"), str(sim / "artifact.csv")
    args = [
        "probe",
        "calibrate",
        meas,
        "--artifact",
        art,
        "--theta-max",
        "20",
        "--report",
        str(report),
    ]
    code, _out, err = run([*args, "--meta", "probe=PLT-B operator=A. Smith", "--meta", "insert=X1"])
    assert code == 0, err
    html = report.read_text(encoding="utf-8")
    for path in (meas, art):
        assert f'{path} <code class="hash" title="SHA-256">SHA-256 {file_sha256(path)}' in html
    assert "<dt>operator</dt><dd>A. Smith</dd>" in html and "<dt>insert</dt><dd>X1</dd>" in html
    assert '<p class="verdict fail">Verdict: fail: approach angle above θ_max = 20°' in html
    code, _out, err = run([*args, "--meta", "=oops"])
    assert code == 1 and "--meta '=oops' is not KEY=VALUE" in err


#: Debian's Chromium (make test installs it; these tests are marked ``browser``, which make
#: check leaves out).
CHROMIUM = (
    shutil.which("chromium")
    or shutil.which("chromium-browser")
    or "chromium (missing: run make chromium)"
)
FLAGS = [
    "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
    "--disable-background-networking", "--disable-component-update", "--disable-sync",
    "--hide-scrollbars",
]  # fmt: skip
#: Painted at the top left after load: green when the page is no wider than the window.
PROBE = (
    '<script>window.addEventListener("load",function(){var d=document.documentElement;'
    'var m=document.createElement("div");m.style.cssText="position:fixed;left:0;top:0;'
    'width:20px;height:20px;z-index:99;background:"+(d.scrollWidth>d.clientWidth?"#f00":"#0f0");'
    "document.body.appendChild(m);});</script>"
)


def _overflows(html: str, tmp_path: Path, width: int) -> bool:
    from PIL import Image

    page, shot = tmp_path / "page.html", tmp_path / f"shot{width}.png"
    page.write_text(html.replace("</body>", PROBE + "</body>"), encoding="utf-8")
    subprocess.run(
        [CHROMIUM, *FLAGS, f"--user-data-dir={tmp_path / 'profile'}", f"--window-size={width},800",
         f"--screenshot={shot}", page.as_uri()],
        capture_output=True, timeout=120, check=False,
    )  # fmt: skip
    pixel = Image.open(shot).convert("RGB").getpixel((5, 5))
    assert pixel in ((0, 255, 0), (255, 0, 0)), pixel
    return pixel == (255, 0, 0)


@pytest.mark.browser
@pytest.mark.slow
def test_no_sideways_scrolling_from_360_px(tmp_path: Path) -> None:
    wide = Table([f"column {i}" for i in range(30)], [[1.23456789] * 30] * 3, caption="wide")
    equation = "DIMI = " + " + ".join(f"{i}.2345*v*f" for i in range(80))
    header = ReportHeader.now(inputs=[__file__], meta={"probe": "PLT-B"}, verdict="pass: ok")
    sections = [Section("A long title " * 8, [Pre(equation), wide, Pre("x" * 400)])]
    html = render_report("honed report", sections, header=header)
    for width in (360, 1280):
        assert not _overflows(html, tmp_path, width), width
    # the probe can fail: a fixed-width block does scroll the page sideways
    assert _overflows(
        html.replace("<main>", '<main><div style="width:900px">x</div>'), tmp_path, 360
    )
