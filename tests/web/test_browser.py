"""End-to-end tests in Debian's Chromium (Playwright): each workbench page loads without console
errors, uploads work, the profiler shows what the Python API computes for the slider's point
(to the displayed digits), Optimize reaches the optimizer's D, and a token is required off
loopback.  Every test writes a screenshot (tests/web/screenshots/, or $HONED_SCREENSHOTS)."""

from __future__ import annotations

import math
import threading
import time
import warnings
import zipfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from tests.web.conftest import PageLog

pytestmark = [pytest.mark.browser, pytest.mark.slow, pytest.mark.xdist_group("browser")]

#: Significant digits the profiler shows for a prediction (profiler.js: fmt(mean, 5)) and for
#: D (fmt(D, 4)): a shown value agrees with the Python API to half a unit of its last digit.
PRED_DIGITS = 5
D_DIGITS = 4


def shown_number(text: str) -> float:
    return float(text.strip().replace("\u2212", "-"))


def assert_shown(text: str, truth: float, digits: int) -> None:
    """``text`` is ``truth`` rounded to ``digits`` significant digits (half a unit, and a hair
    for the float64 arithmetic that differs between the two sides)."""
    value = shown_number(text)
    if truth == 0:
        assert value == 0
        return
    half_unit = 0.5 * 10 ** (math.floor(math.log10(abs(truth))) - digits + 1)
    assert abs(value - truth) <= half_unit * (1 + 1e-9), (text, truth)


def _quiet() -> Any:
    ctx = warnings.catch_warnings()
    ctx.__enter__()
    warnings.simplefilter("ignore")
    return ctx


def _point(page: Any, names: list[str]) -> np.ndarray:
    return np.array([[float(page.locator(f'[data-value="{n}"]').input_value()) for n in names]])


def _load_paper(log: PageLog, live: str) -> Any:
    page = log.page
    page.goto(f"{live}/doe")
    page.click("#load-example")
    page.wait_for_selector('[data-pred="T"]')
    page.wait_for_selector('[data-pred="D"]')
    return page


def test_every_page_loads_without_console_errors(page: PageLog, live: str) -> None:
    for path, name in (("/", "home"), ("/doe", "doe-empty"), ("/probe", "probe-empty"),
                       ("/edge", "edge-empty")):  # fmt: skip
        page.page.goto(f"{live}{path}")
        page.page.wait_for_load_state("networkidle")
        assert page.page.title().startswith("honed workbench")
        page.shot(name)
    assert page.errors == []


def test_profiler_slider_shows_the_python_prediction(page: PageLog, live: str) -> None:
    from honed.doe.optimize import evaluate_desirability
    from honed.io.doe import load_optimization_spec, paper_spec_path
    from honed.workflows.doe import build_problem

    pg = _load_paper(page, live)
    problem = build_problem(load_optimization_spec(paper_spec_path("II")))
    names = list(problem.factors)
    before = pg.inner_text('[data-pred="T"]')
    pg.locator('[data-slider="v"]').fill("30")
    pg.locator('[data-slider="f"]').fill("0.07")
    after = pg.inner_text('[data-pred="T"]')
    assert after != before
    x = _point(pg, names)
    assert x[0, 0] == 30.0 and x[0, 1] == pytest.approx(0.07)
    for name, fn in problem.responses.items():
        assert_shown(pg.inner_text(f'[data-pred="{name}"]'), float(fn(x)[0]), PRED_DIGITS)
    ctx = _quiet()
    try:
        point = evaluate_desirability(dict(zip(names, x[0], strict=True)), problem.responses,
                                      problem.goals, names)  # fmt: skip
    finally:
        ctx.__exit__(None, None, None)
    assert_shown(pg.inner_text('[data-pred="D"]'), point.overall, D_DIGITS)
    for name, d in point.desirability.items():
        assert_shown(pg.inner_text(f'[data-d="{name}"]').removeprefix("d = "), d, D_DIGITS)
    # a goal edited in place changes d at once (no round trip)
    pg.locator('[data-field="high"][data-response="T"]').fill("30")
    pg.locator('[data-field="high"][data-response="T"]').dispatch_event("change")
    t = float(problem.responses["T"](x)[0])
    assert_shown(pg.inner_text('[data-d="T"]').removeprefix("d = "), (t - 5) / (30 - 5), D_DIGITS)
    page.shot("doe-profiler")
    assert page.errors == []


def test_optimize_reaches_the_optimizers_D(page: PageLog, live: str) -> None:
    from honed.io.doe import paper_spec_path
    from honed.workflows import doe

    pg = _load_paper(page, live)
    pg.click("#optimize")
    pg.wait_for_selector("#optimum-d", state="attached")
    ctx = _quiet()
    try:
        want = doe.optimize(paper_spec_path("II")).to_dict()
    finally:
        ctx.__exit__(None, None, None)
    assert_shown(pg.inner_text('[data-pred="D"]'), want["overall"], D_DIGITS)
    for name, value in want["factors"].items():
        assert float(pg.locator(f'[data-value="{name}"]').input_value()) == pytest.approx(value)
    rows = pg.locator("#alternatives tbody tr")
    assert rows.count() == 1 + len(want["alternatives"])
    pg.wait_for_timeout(300)
    page.shot("doe-optimum")
    assert page.errors == []


def test_region_and_box_goal_reach_the_optimizer(page: PageLog, live: str, tmp_path: Path) -> None:
    """A sphere, a linear constraint and a box goal set on the page: the optimum is honed doe
    optimize of the same spec, the page lists the region and the contour draws its sphere."""
    from honed.io.doe import paper_spec_path
    from honed.workflows import doe

    pg = _load_paper(page, live)
    pg.fill("#region-sphere", "2")
    pg.fill("#region-constraints", "v + 100*f <= 40")
    pg.locator("#region-constraints").dispatch_event("change")
    pg.select_option('[data-goal="T"]', "box")
    pg.click("#optimize")
    pg.wait_for_selector("#optimum-d", state="attached")
    spec = tmp_path / "g2-region.toml"
    text = paper_spec_path("II").read_text(encoding="utf-8")
    text = text.replace('goal = "maximize"\nlow = 5.0', 'goal = "box"\nlow = 5.0', 1)
    spec.write_text(text + '\n[region]\nsphere = 2.0\nconstraints = ["v + 100*f <= 40"]\n')
    ctx = _quiet()
    try:
        want = doe.optimize(spec).to_dict()
    finally:
        ctx.__exit__(None, None, None)
    assert want["desirability"]["T"] == 1.0  # the box goal, not the maximize ramp
    assert_shown(pg.inner_text('[data-pred="D"]'), want["overall"], D_DIGITS)
    for name, value in want["factors"].items():
        assert float(pg.locator(f'[data-value="{name}"]').input_value()) == pytest.approx(value)
    facts = pg.inner_text("#optimum-region")
    assert "sphere of radius 2 (coded units)" in facts and "v + 100*f <= 40" in facts
    assert pg.locator("#optimum-intervals tbody tr").count() == len(want["responses"])
    drawn = pg.evaluate(
        "() => document.getElementById('contour-plot').data.map((t) => t.name || '')"
    )
    assert any(n.startswith("sphere") for n in drawn) and "v + 100*f <= 40" in drawn
    pg.wait_for_timeout(300)
    page.shot("doe-region")
    assert page.errors == []


def test_upload_runs_fit_and_profile_with_intervals(
    page: PageLog, live: str, tmp_path: Path
) -> None:
    from honed.doe.rsm import predict_response
    from honed.io.doe import read_paper_table3
    from honed.workflows import doe

    csv = tmp_path / "table3.csv"
    read_paper_table3().to_csv(csv, index=False)
    pg = page.page
    pg.goto(f"{live}/doe")
    pg.set_input_files("#upload", str(csv))
    pg.wait_for_selector('[data-role="v"]')
    pg.select_option("#model", "2fi")
    pg.select_option("#reduce", "0.1")
    for col in ("sigma_c", "sigma_l", "DIMI", "Ra"):
        pg.select_option(f'[data-role="{col}"]', "ignore")
    assert pg.locator('[data-role="v"]').input_value() == "factor"
    assert pg.locator('[data-role="T"]').input_value() == "response"
    pg.click("#fit")
    pg.wait_for_selector('[data-pred="T"]')
    pg.wait_for_selector("#diag-plot .main-svg")
    pg.locator('[data-slider="alpha"]').fill("3")
    names = ["v", "f", "d", "alpha", "r"]
    x = _point(pg, names)
    factors = {
        "v": (10, 38),
        "f": (0.04, 0.22),
        "d": (0.25, 1.0),
        "alpha": (-6, 6),
        "r": (0.4, 1.2),
    }
    ctx = _quiet()
    try:
        fit = doe.fit(csv, factors, "T", model="2fi", reduce=0.1, hierarchy=True).fit
        want = predict_response(fit, x, interval="confidence", level=0.95)
    finally:
        ctx.__exit__(None, None, None)
    assert_shown(pg.inner_text('[data-pred="T"]'), float(want.mean[0]), PRED_DIGITS)
    ci = pg.inner_text('[data-ci="T"]').split("CI ")[1].split(" … ")
    assert_shown(ci[0], float(want.lower[0]), 4)
    assert_shown(ci[1], float(want.upper[0]), 4)
    page.shot("doe-fit")
    assert page.errors == []


def test_small_screen_has_no_page_overflow(chromium: Any, live: str) -> None:
    context = chromium.new_context(viewport={"width": 360, "height": 740})
    log = PageLog(context.new_page())
    try:
        for path in ("/doe", "/probe", "/edge"):
            log.page.goto(f"{live}{path}")
            if path == "/doe":
                log.page.click("#load-example")
                log.page.wait_for_selector('[data-pred="D"]')
            width = log.page.evaluate("() => document.documentElement.scrollWidth")
            assert width <= 361, f"{path} is {width} px wide at 360 px"
            log.shot(f"mobile{path.replace('/', '-')}")
        assert log.errors == []
    finally:
        context.close()


def test_probe_page_calibrates(page: PageLog, live: str) -> None:
    pg = page.page
    pg.goto(f"{live}/probe")
    pg.click("#load-example")
    pg.wait_for_function("() => document.getElementById('measurements').options.length > 0")
    pg.click("#calibrate")
    pg.wait_for_selector("[data-verdict]")
    assert pg.inner_text("[data-verdict]") == "pass"
    pg.wait_for_selector("#residual-plot .main-svg")
    assert pg.locator("#budget tbody tr").count() >= 2
    with pg.expect_download() as dl:
        pg.click('[data-download="qif"] button')
    assert dl.value.suggested_filename == "qualification.qif"
    pg.wait_for_timeout(300)
    page.shot("probe")
    assert page.errors == []


def _scan_zip(tmp_path: Path, count: int) -> Path:
    from honed.workflows.workbench import example_files

    folder = tmp_path / "scans"
    example_files("edge-synthetic", folder, scans=count, rng=5)
    archive = tmp_path / "scans.zip"
    with zipfile.ZipFile(archive, "w") as zf:
        for f in sorted(folder.glob("*.csv")):
            zf.write(f, f"lot7/{f.name}")
    return archive


def test_edge_page_job_survives_reload(page: PageLog, live: str, tmp_path: Path) -> None:
    pg = page.page
    pg.goto(f"{live}/edge")
    pg.set_input_files("#upload", str(_scan_zip(tmp_path, 12)))
    pg.wait_for_function(
        "() => document.getElementById('data-status').textContent.includes('scan file')"
    )
    pg.fill("#lot", "BROWSER-LOT")
    pg.click("#start")
    pg.wait_for_function("() => document.getElementById('job-status').dataset.state === 'finished'")
    assert pg.locator("#results-body tr").count() == 12
    assert "#job=" in pg.url
    pg.reload()
    pg.wait_for_function("() => document.getElementById('job-status').dataset.state === 'finished'")
    assert pg.locator("#results-body tr").count() == 12
    pg.locator("#results-body tr").nth(3).click()
    pg.wait_for_selector("#overlay-plot .main-svg")
    pg.fill("#lot-filter", "BROWSER-LOT")
    pg.click("#spc")
    pg.wait_for_selector("#spc-plot .main-svg")
    assert shown_number(pg.inner_text('[data-capability="Cpk"]')) > 0
    pg.wait_for_timeout(300)
    page.shot("edge")
    assert page.errors == []


# ------------------------------------------------------------------------ token off loopback


@pytest.fixture(scope="module")
def guarded(store_url: str) -> Iterator[str]:
    """A server configured as off loopback (token required), listening on 127.0.0.1 here."""
    import uvicorn

    from honed.web.app import create_app
    from honed.web.config import make_config
    from honed.web.server import bind

    sock = bind("127.0.0.1", 0)
    cfg = make_config(host="0.0.0.0", port=sock.getsockname()[1], store=store_url)
    server = uvicorn.Server(uvicorn.Config(create_app(cfg), log_level="warning"))
    thread = threading.Thread(target=server.run, kwargs={"sockets": [sock]}, daemon=True)
    thread.start()
    while not server.started:
        time.sleep(0.02)
    assert cfg.token
    yield f"http://127.0.0.1:{cfg.port}|{cfg.token}"
    server.should_exit = True
    thread.join(10)
    sock.close()


def test_token_required_off_loopback(page: PageLog, guarded: str) -> None:
    base, token = guarded.split("|")
    pg = page.page
    response = pg.goto(f"{base}/doe")
    assert response is not None and response.status == 401
    assert "Access token needed" in pg.inner_text("h1")
    page.shot("token-required")
    page.errors.clear()  # the 401 of the page itself is logged by Chromium
    response = pg.goto(f"{base}/doe?token={token}")
    assert pg.url == f"{base}/doe"  # the token left the address bar
    pg.click("#load-example")
    pg.wait_for_selector('[data-pred="D"]')  # API calls carry the cookie
    cookies = pg.context.cookies()
    assert cookies and cookies[0]["httpOnly"] and cookies[0]["sameSite"] == "Strict"
    assert page.errors == []
