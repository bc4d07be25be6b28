"""The browser dashboard (issue 6): first load of the console, live plots' rate and lag.

Headless Chromium (Debian's, under Playwright) against a real service with its embedded twin.

- First load: a fresh browser context (empty cache) logged in, navigated to #/console; the
  time from the navigation's start to the first drawing of the bench status (the page marks it
  `trackbench:bench-status`), median of LOADS.
- Live: the paper plan's first stop at 1 kHz, watched in #/live/ID with every plot while 19
  more clients watch over the WebSocket (20 in all, issue 11), once on a quiet machine and once
  beside a CPU hog. After each drawing the page emits `trackbench:live-render` with the newest
  sample drawn and its frame's `wall_s` (the UNIX time the worker handed that sample on).
  Rate: drawings per second while the run streams. Lag: the drawing's wall clock minus
  `wall_s` (browser and bench on one machine, one clock), p95 over the drawings.
"""

from __future__ import annotations

import asyncio
import contextlib
import statistics
import tempfile
import threading
from collections.abc import Iterator
from pathlib import Path

import numpy as np
from playwright.sync_api import Browser, BrowserContext, sync_playwright
from tests.browser.pages import ARGS, CHROMIUM, VIEWPORT, wait_for_js
from tests.server import PASSWORDS, Service

from benchmarks.report import Figure, cpu_hog
from benchmarks.service import _client

LOADS = 7
USER = "tech"
WATCHERS = 19  # beside the browser: 20 clients
# ~14 s of bench time at 1 kHz, lockstep paced to real time (the service's default on the twin)
RUN = {"plan": "paper", "stops": [1]}
RUN_TIMEOUT_MS = 120_000
RECORDER = """
window.__renders = [];
document.addEventListener("trackbench:live-render", (e) => {
  const wall = e.detail.wallS === null ? NaN : Date.now() - 1e3 * e.detail.wallS;
  window.__renders.push([performance.now(), e.detail.t_s, e.detail.receivedAt, wall]);
});
"""
MARK = "trackbench:bench-status"


def _context(browser: Browser, service: Service) -> BrowserContext:
    """A fresh context (empty cache) with the technician's session cookie."""
    context = browser.new_context(viewport=VIEWPORT)
    answer = context.request.post(
        f"{service.url}/api/v1/auth/login",
        data={"username": USER, "password": PASSWORDS[USER]},
    )
    assert answer.ok, answer.text()
    return context


def first_load(browser: Browser, service: Service) -> Figure:
    marks, ready = [], []
    for _ in range(LOADS):
        context = _context(browser, service)
        try:
            page = context.new_page()
            page.goto(f"{service.url}/#/console")
            wait_for_js(page, f"performance.getEntriesByName('{MARK}').length > 0")
            marks.append(page.evaluate(f"performance.getEntriesByName('{MARK}')[0].startTime"))
            ready.append(
                page.evaluate(
                    "performance.getEntriesByType('navigation')[0].domContentLoadedEventEnd"
                )
            )
        finally:
            context.close()
    return Figure(
        "console first load: to the bench status drawn",
        statistics.median(marks),
        "ms",
        1000,
        note=f"median of {LOADS} cold loads, max {max(marks):.0f} ms;"
        f" DOMContentLoaded {statistics.median(ready):.0f} ms",
    )


def _watchers(service: Service, run_id: int) -> threading.Thread:
    """WATCHERS WebSocket clients of the run's live stream, in a thread until its end."""
    url = service.url.replace("http", "ws") + f"/api/v1/runs/{run_id}/live"
    token = service.login(USER)

    async def watch() -> None:
        await asyncio.gather(*(_client(url, token, [], []) for _ in range(WATCHERS)))

    thread = threading.Thread(target=asyncio.run, args=(watch(),), daemon=True)
    thread.start()
    return thread


def live(browser: Browser, service: Service, hogged: bool) -> Iterator[Figure]:
    context = _context(browser, service)
    beside = " beside a CPU hog" if hogged else ""
    try:
        page = context.new_page()
        page.add_init_script(RECORDER)
        with cpu_hog() if hogged else contextlib.nullcontext():
            origin = {"Origin": service.url}  # a request with the session cookie names its page
            run = context.request.post(f"{service.url}/api/v1/runs", data=RUN, headers=origin)
            assert run.ok, run.text()
            run_id = run.json()["id"]
            launch = f"{service.url}/api/v1/runs/{run_id}/launch"
            assert context.request.post(launch, headers=origin).ok
            watchers = _watchers(service, run_id)
            page.goto(f"{service.url}/#/live/{run_id}")
            wait_for_js(
                page,
                "['completed', 'aborted', 'failed'].includes("
                "document.querySelector('.status')?.dataset.status)",
                timeout=RUN_TIMEOUT_MS,
            )
            watchers.join(30)
        renders = np.array(page.evaluate("window.__renders"))
        points = page.evaluate(
            "Math.max(...[...document.querySelectorAll('.live-plot')]"
            ".flatMap(p => (p.data || []).map(t => t.x.length)))"
        )
        status = page.locator(".status").get_attribute("data-status")
    finally:
        context.close()
    streaming = renders[renders[:, 1] > 0]  # drawings with bench data in them
    drawn_at, t_s, _, lag = streaming.T
    span_s = (drawn_at[-1] - drawn_at[0]) / 1e3
    rate = (len(streaming) - 1) / span_s
    lag = lag[np.isfinite(lag)]
    yield Figure(
        f"live view: plot updates while the run streams{beside}",
        rate,
        "Hz",
        10,
        better="higher",
        note=f"{len(streaming)} drawings in {span_s:.1f} s, {t_s[-1]:.1f} s of bench data at"
        f" 25 frames/s; run {status}; at most {points} points per trace",
    )
    yield Figure(
        f"live view: behind the bench p95, {WATCHERS + 1} clients{beside}",
        float(np.percentile(lag, 95)),
        "ms",
        1000 if hogged else 250,
        note=f"median {np.median(lag):.0f} ms, max {lag.max():.0f} ms",
    )


def figures() -> Iterator[Figure]:
    with tempfile.TemporaryDirectory(prefix="trackbench-bench-") as directory:
        service = Service(Path(directory)).start()
        try:
            service.add_users()
            with sync_playwright() as playwright:
                browser = playwright.chromium.launch(executable_path=str(CHROMIUM), args=ARGS)
                try:
                    yield first_load(browser, service)
                    yield from live(browser, service, hogged=False)
                    yield from live(browser, service, hogged=True)
                finally:
                    browser.close()
        finally:
            service.close()
