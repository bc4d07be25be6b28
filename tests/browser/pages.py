"""Helpers for the browser tests: Debian's Chromium under Playwright, logging in, screenshots."""

from __future__ import annotations

import time
import weakref
from pathlib import Path

from playwright.sync_api import Browser, BrowserContext, Page, expect

from tests.server import PASSWORDS, Service

CHROMIUM = Path("/usr/bin/chromium")  # Debian's, installed by `make test`: no browser download
ARGS = [
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
]
SCREENSHOTS = Path(__file__).resolve().parents[2] / "artifacts" / "screenshots"
VIEWPORT = {"width": 1400, "height": 1000}
LOGIN_TIMEOUT_MS = 30_000
# what Chromium logged against the Content-Security-Policy, per page (issue 15)
_VIOLATIONS: weakref.WeakKeyDictionary[Page, list[str]] = weakref.WeakKeyDictionary()


def log_in(browser: Browser, service: Service, user: str) -> tuple[BrowserContext, Page]:
    """A fresh context (its own cookies) logged in through the login page."""
    context = browser.new_context(viewport=VIEWPORT, accept_downloads=True)
    page = context.new_page()
    violations = _VIOLATIONS.setdefault(page, [])
    page.on(
        "console",
        lambda m: violations.append(m.text) if "Content Security Policy" in m.text else None,
    )
    page.goto(f"{service.url}/")
    page.get_by_label("User name").fill(user)
    page.get_by_label("Password").fill(PASSWORDS[user])
    page.get_by_role("button", name="Log in").click()
    # argon2 and the console's first requests: ≈ 0.3 s alone, seen over Playwright's 5 s once
    # beside a CI run on this 2-core machine
    expect(page.locator("#who")).to_contain_text(user, timeout=LOGIN_TIMEOUT_MS)
    return context, page


def csp_violations(page: Page) -> list[str]:
    """The page's console errors against the service's Content-Security-Policy so far."""
    return list(_VIOLATIONS.get(page, []))


def wait_for_js(page: Page, expression: str, timeout: float = 30_000) -> None:
    """Until a JavaScript expression is truthy (timeout in ms, as Playwright's). Not
    `page.wait_for_function`: it compiles its predicate with eval, which the dashboard's CSP
    forbids (issue 15); `evaluate` runs it as the page's debugger would."""
    deadline = time.monotonic() + timeout / 1000.0
    while not page.evaluate(expression):
        if time.monotonic() > deadline:
            raise AssertionError(f"still false after {timeout / 1000.0:g} s: {expression}")
        page.wait_for_timeout(50)


def screenshot(page: Page, name: str) -> None:
    """A full-page screenshot in artifacts/screenshots/ (kept as a test artifact)."""
    SCREENSHOTS.mkdir(parents=True, exist_ok=True)
    # written here, not by Playwright: its file writes start an executor thread that outlives
    # the test (the suite fails tests on leaked threads)
    (SCREENSHOTS / f"{name}.png").write_bytes(page.screenshot(full_page=True))


def point_counts(page: Page, plot_id: str) -> list[int]:
    """How many points each trace of a plotly plot holds now."""
    return page.evaluate(
        "id => (document.getElementById(id).data || []).map(t => (t.x || []).length)", plot_id
    )
