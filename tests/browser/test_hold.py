"""Hold and resume in the live view, in a real browser (issue 18): a technician holds a run
during its brake, sees it held at rest with Resume enabled, resumes it, and the run completes
with the hold in its events."""

from __future__ import annotations

import pytest
from playwright.sync_api import Browser, expect

from tests.api.helpers import launch, wait_until
from tests.browser.pages import log_in, screenshot
from tests.plans import slow_stop_body
from tests.server import Service

pytestmark = pytest.mark.browser

HELD_MS = 30_000  # the spindles from ≈ 900 rpm to rest at 2 MPa, and a loaded machine


def test_a_run_held_while_braking_resumes_to_completion(browser: Browser, service: Service) -> None:
    with service.client("tech") as tech:
        run_id = launch(tech, plan=slow_stop_body())
        context, page = log_in(browser, service, "tech")
        try:
            page.goto(f"{service.url}/#/live/{run_id}")
            hold = page.get_by_role("button", name="Hold")
            resume = page.get_by_role("button", name="Resume")
            expect(hold).to_be_visible()
            expect(resume).to_be_hidden()
            wait_until(
                tech, run_id, lambda r: (r.get("progress") or {}).get("step_kind") == "brake"
            )
            hold.click()
            note = page.locator("[data-field=hold]")
            expect(note).to_contain_text("Held at rest", timeout=HELD_MS)
            expect(hold).to_be_hidden()
            expect(resume).to_be_enabled()
            expect(page.locator(".progress-text")).to_contain_text("held")
            screenshot(page, "live-held")
            resume.click()
            expect(page.locator(".run-end")).to_contain_text("ended: completed", timeout=60_000)
            events = page.locator("[data-field=events] [data-kind=hold]")
            expect(events).to_have_count(3)
            expect(events.last).to_contain_text("held by the operator in step 2")
        finally:
            context.close()
