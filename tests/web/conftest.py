"""Fixtures of the workbench tests: one app and store per session, one live server and one
Chromium per session (browser tests), screenshots under ``$HONED_SCREENSHOTS`` or
``tests/web/screenshots/`` (ignored by git)."""

from __future__ import annotations

import os
import shutil
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

pytest.importorskip("fastapi", reason="the workbench needs the web extra")

#: Headless Chromium flags this machine needs (env library, machine notes): no background
#: networking (the closed network refuses it), no sandbox as root, no GPU.
CHROMIUM_ARGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]
CHROMIUM = "/usr/bin/chromium"
SCREENSHOTS = Path(os.environ.get("HONED_SCREENSHOTS", Path(__file__).parent / "screenshots"))
#: The loopback address the in-process client pretends to be (the Host check wants it).
BASE = "http://127.0.0.1:8765"


@pytest.fixture(scope="session")
def store_url(tmp_path_factory: pytest.TempPathFactory) -> str:
    return f"sqlite:///{tmp_path_factory.mktemp('store') / 'web.sqlite3'}"


@pytest.fixture(scope="session")
def app(store_url: str) -> Any:
    from honed.web.app import create_app
    from honed.web.config import make_config

    return create_app(make_config(store=store_url, max_upload_mb=4))


@pytest.fixture(scope="session")
def client(app: Any) -> Iterator[Any]:
    from fastapi.testclient import TestClient

    with TestClient(app, base_url=BASE) as c:
        yield c


@pytest.fixture(scope="session")
def paper_workspace(client: Any) -> dict[str, Any]:
    """A workspace with the paper's Table 3 and the group II spec."""
    response = client.post("/api/workspaces", json={"example": "doe-paper"})
    assert response.status_code == 201, response.text
    return dict(response.json())


@pytest.fixture(scope="session")
def live(store_url: str, tmp_path_factory: pytest.TempPathFactory) -> Iterator[str]:
    """A real uvicorn server on a free loopback port; yields its base URL."""
    import uvicorn

    from honed.web.app import create_app
    from honed.web.config import make_config
    from honed.web.server import bind

    sock = bind("127.0.0.1", 0)
    port = sock.getsockname()[1]
    app = create_app(make_config(port=port, store=store_url))
    server = uvicorn.Server(uvicorn.Config(app, log_level="warning", access_log=False))
    thread = threading.Thread(target=server.run, kwargs={"sockets": [sock]}, daemon=True)
    thread.start()
    deadline = time.monotonic() + 30
    while not server.started:
        if time.monotonic() > deadline:  # pragma: no cover - a broken start
            raise RuntimeError("the workbench did not start within 30 s")
        time.sleep(0.02)
    yield f"http://127.0.0.1:{port}"
    server.should_exit = True
    thread.join(10)
    sock.close()


@pytest.fixture(scope="session")
def chromium() -> Iterator[Any]:
    """Debian's Chromium driven by Playwright (never a downloaded browser)."""
    if not os.access(CHROMIUM, os.X_OK):
        # a browser test that skips checks nothing: make check leaves the marker out, make
        # test installs Chromium first
        pytest.fail(f"{CHROMIUM} is missing; run `make chromium` (make test does)")
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        yield browser
        browser.close()


class PageLog:
    """A page with its console errors and uncaught exceptions collected."""

    def __init__(self, page: Any) -> None:
        self.page = page
        self.errors: list[str] = []
        page.on("console", self._console)
        page.on("pageerror", lambda exc: self.errors.append(f"uncaught: {exc}"))

    def _console(self, msg: Any) -> None:
        if msg.type in ("error", "assert"):
            self.errors.append(f"console.{msg.type}: {msg.text}")

    def shot(self, name: str) -> Path:
        SCREENSHOTS.mkdir(parents=True, exist_ok=True)
        path = SCREENSHOTS / f"{name}.png"
        self.page.screenshot(path=str(path), full_page=True)
        return path


@pytest.fixture
def page(chromium: Any) -> Iterator[PageLog]:
    context = chromium.new_context(viewport={"width": 1280, "height": 900}, accept_downloads=True)
    pg = context.new_page()
    pg.set_default_timeout(60_000)
    yield PageLog(pg)
    context.close()


def has_chromium() -> bool:
    return os.access(CHROMIUM, os.X_OK) or shutil.which("chromium") is not None
