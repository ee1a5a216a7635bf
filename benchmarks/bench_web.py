"""The workbench (``honed serve``): profiler update time in the browser, API latency under
concurrent clients, and an edge batch job's throughput against the command line's batch.

1. Profiler: the paper's tolerance-group II problem (5 factors, 4 responses with goals and 2
   reported) loaded in Debian's Chromium; a slider is moved ``PROFILER_MOVES`` times and each
   update is timed from the ``input`` event to the end of the page's update (the SVG paths of
   every panel rewritten), and to the next animation frame.  Target: p95 <= 50 ms.
2. API: ``CLIENTS`` concurrent clients on loopback each post ``REQUESTS`` DOE fits
   (``/api/doe/fit``, Table 3, 2FI model reduced at 0.10); latency p50/p95 and throughput,
   beside one client alone and the workflow called in process.
3. Edge: ``SCANS`` synthetic profiles measured as a workbench job (upload already in the
   workspace) against ``workflows.edge.radius(..., out=...)``, the command line's batch
   (``honed edge radius DIR --out radii.jsonl``) without its start-up.  Target: within 10 %.

``python -m benchmarks web``; numbers in docs/web.md.
"""

from __future__ import annotations

import json
import os
import statistics
import tempfile
import threading
import time
import warnings
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

PROFILER_MOVES = 200
CLIENTS = 20
REQUESTS = 10
SCANS = 1000
CHROMIUM = "/usr/bin/chromium"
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
FACTORS = {"v": [10, 38], "f": [0.04, 0.22], "d": [0.25, 1.0], "alpha": [-6, 6], "r": [0.4, 1.2]}


def _pct(values: list[float], q: float) -> float:
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, int(round(q * (len(ordered) - 1))))]


class Live:
    """A uvicorn server of the workbench on a free loopback port."""

    def __init__(self, store: str) -> None:
        import uvicorn

        from honed.web.app import create_app
        from honed.web.config import make_config
        from honed.web.server import bind

        self.sock = bind("127.0.0.1", 0)
        self.port = self.sock.getsockname()[1]
        self.app = create_app(make_config(port=self.port, store=store))
        self.server = uvicorn.Server(
            uvicorn.Config(self.app, log_level="warning", access_log=False)
        )
        self.thread = threading.Thread(
            target=self.server.run, kwargs={"sockets": [self.sock]}, daemon=True
        )

    def __enter__(self) -> Live:
        self.thread.start()
        while not self.server.started:
            time.sleep(0.02)
        return self

    def __exit__(self, *exc: object) -> None:
        self.server.should_exit = True
        self.thread.join(10)
        self.sock.close()

    @property
    def url(self) -> str:
        return f"http://127.0.0.1:{self.port}"


def bench_profiler(live: Live) -> dict[str, float]:
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        page = browser.new_page(viewport={"width": 1280, "height": 900})
        page.goto(f"{live.url}/doe")
        page.click("#load-example")
        page.wait_for_selector('[data-pred="D"]')
        times = page.evaluate(
            """async (moves) => {
              const slider = document.querySelector('[data-slider="v"]');
              const sync = [], frame = [];
              for (let i = 0; i < moves; i++) {
                slider.value = String(10 + 2 * (i % 15));
                const t0 = performance.now();
                slider.dispatchEvent(new Event("input"));
                sync.push(performance.now() - t0);
                await new Promise((r) => requestAnimationFrame(() => r()));
                frame.push(performance.now() - t0);
              }
              return { sync, frame };
            }""",
            PROFILER_MOVES,
        )
        browser.close()
    sync, frame = times["sync"], times["frame"]
    return {
        "update_p50_ms": statistics.median(sync),
        "update_p95_ms": _pct(sync, 0.95),
        "frame_p50_ms": statistics.median(frame),
        "frame_p95_ms": _pct(frame, 0.95),
    }


def bench_api(live: Live) -> dict[str, float]:
    import httpx2 as httpx  # the maintained fork fastapi.testclient uses (dev extra)

    from honed.workflows import doe

    with httpx.Client(base_url=live.url, timeout=120) as c:
        ws = c.post("/api/workspaces", json={"example": "doe-paper"}).json()["workspace"]
    body = {"workspace": ws, "file": "subhas2000_table3.csv", "factors": FACTORS,
            "response": "T", "model": "2fi", "reduce": 0.1}  # fmt: skip

    def client(n: int) -> list[float]:
        out = []
        with httpx.Client(base_url=live.url, timeout=120) as c:
            for _ in range(n):
                t0 = time.perf_counter()
                r = c.post("/api/doe/fit", json=body)
                out.append(time.perf_counter() - t0)
                assert r.status_code == 200, r.text
        return out

    client(3)  # warm: imports, first fit
    alone = client(REQUESTS)
    t0 = time.perf_counter()
    with ThreadPoolExecutor(CLIENTS) as pool:
        lat = [x for part in pool.map(client, [REQUESTS] * CLIENTS) for x in part]
    wall = time.perf_counter() - t0
    table = live.app.state.workspaces.get(ws).inputs / "subhas2000_table3.csv"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        t1 = time.perf_counter()
        for _ in range(REQUESTS):
            doe.fit(table, FACTORS, "T", model="2fi", reduce=0.1)
        direct = (time.perf_counter() - t1) / REQUESTS
    return {
        "one_client_p50_ms": 1e3 * statistics.median(alone),
        "p50_ms": 1e3 * statistics.median(lat),
        "p95_ms": 1e3 * _pct(lat, 0.95),
        "throughput_per_s": len(lat) / wall,
        "in_process_ms": 1e3 * direct,
    }


def bench_edge(live: Live) -> dict[str, float]:
    import httpx2 as httpx  # the maintained fork fastapi.testclient uses (dev extra)

    from honed.workflows import edge
    from honed.workflows.workbench import example_files

    with httpx.Client(base_url=live.url, timeout=600) as c:
        ws = c.post("/api/workspaces").json()["workspace"]
        inputs = live.app.state.workspaces.get(ws).inputs
        example_files("edge-synthetic", inputs, scans=SCANS, rng=1)
        t0 = time.perf_counter()
        job = c.post("/api/edge/jobs", json={"workspace": ws}).json()["job"]
        while True:
            state = c.get(f"/api/edge/jobs/{job}", params={"offset": 10**6}).json()
            if state["status"] not in ("queued", "running"):
                break
            time.sleep(0.1)
        web = time.perf_counter() - t0
        assert state["measured"] == SCANS, state["message"]
    with tempfile.TemporaryDirectory() as tmp:
        paths = sorted(inputs.glob("*.csv"))
        t1 = time.perf_counter()
        done = edge.radius(paths, out=Path(tmp) / "radii.jsonl")
        cli = time.perf_counter() - t1
        assert done.computed == SCANS
    return {"web_s": web, "cli_batch_s": cli, "web_per_s": SCANS / web, "cli_per_s": SCANS / cli}


def main() -> None:
    load = os.getloadavg()[0]
    print(f"load average at start: {load:.1f} on {os.cpu_count()} cores (a shared machine)")
    with tempfile.TemporaryDirectory() as tmp, Live(f"sqlite:///{tmp}/bench.sqlite3") as live:
        if os.access(CHROMIUM, os.X_OK):
            prof = bench_profiler(live)
            print(
                f"profiler (group II: 5 factors, 6 responses, 4 goals; {PROFILER_MOVES} moves): "
                f"update p50 {prof['update_p50_ms']:.2f} ms, p95 {prof['update_p95_ms']:.2f} ms; "
                f"to next frame p50 {prof['frame_p50_ms']:.1f} ms, p95 {prof['frame_p95_ms']:.1f} "
                "ms (target p95 <= 50 ms)"
            )
        else:
            print(f"profiler: skipped ({CHROMIUM} missing; make chromium)")
        api = bench_api(live)
        print(
            f"doe fit API, {CLIENTS} concurrent clients x {REQUESTS}: p50 {api['p50_ms']:.0f} ms, "
            f"p95 {api['p95_ms']:.0f} ms, {api['throughput_per_s']:.1f} fits/s; one client "
            f"p50 {api['one_client_p50_ms']:.1f} ms; in process {api['in_process_ms']:.1f} ms"
        )
        ed = bench_edge(live)
        print(
            f"edge {SCANS} scans: web job {ed['web_s']:.2f} s ({ed['web_per_s']:.0f}/s), "
            f"CLI batch {ed['cli_batch_s']:.2f} s ({ed['cli_per_s']:.0f}/s); "
            f"ratio {ed['web_per_s'] / ed['cli_per_s']:.3f} (target >= 0.90)"
        )
        print(json.dumps({"profiler": prof if os.access(CHROMIUM, os.X_OK) else None,
                          "api": api, "edge": ed}))  # fmt: skip
    print(f"load average at end: {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main()
