"""The alarm page in a real browser (issue 18): a run beyond a lowered overspeed limit raises
critical alarms; the technician's next launch is refused with a link to them, acknowledges each
with a comment, and the bench launches again."""

from __future__ import annotations

import pytest
from playwright.sync_api import Browser, expect

from tests.api.helpers import launch, wait_end
from tests.api.test_alarms import LOWERED, RESTORED, SHORT
from tests.api.test_estop import RESET
from tests.browser.pages import log_in, screenshot
from tests.server import Service

pytestmark = pytest.mark.browser


def test_critical_alarms_are_found_acknowledged_and_free_the_bench(
    browser: Browser, service: Service
) -> None:
    with service.client("admin") as admin, service.client("tech") as tech:
        assert admin.put("/api/v1/benches/1/limits", json=LOWERED).status_code == 200
        run_id = launch(tech, **SHORT)
        assert wait_end(tech, run_id)["status"] == "aborted"
        assert admin.put("/api/v1/benches/1/limits", json=RESTORED).status_code == 200
        assert tech.post("/api/v1/benches/1/estop/reset", json=RESET).status_code == 200
        context, page = log_in(browser, service, "tech")
        try:
            page.get_by_role("button", name="Launch").click()
            message = page.locator("form.setup > .form-message")
            expect(message).to_contain_text("critical alarm nobody has acknowledged")
            message.get_by_role("link", name="Acknowledge its alarms").click()
            expect(page.get_by_label("Acknowledged")).to_have_value("unacknowledged")
            expect(page.get_by_label("Level")).to_have_value("critical")
            expect(page.get_by_label("Bench")).to_have_value("1")
            rows = page.locator(".alarms-table tbody tr")
            expect(rows.first).to_contain_text("overspeed: speed_rpm")
            count = rows.count()
            assert count >= 1
            ids = [
                int(rows.nth(k).get_by_role("textbox").get_attribute("aria-label").split()[-1])
                for k in range(count)
            ]
            screenshot(page, "alarms")
            for alarm_id in ids:
                page.get_by_label(f"Comment on alarm {alarm_id}").fill("ok")
                page.get_by_role("button", name=f"Acknowledge alarm {alarm_id}").click()
                expect(rows.first).to_contain_text("at least 3 characters")
                page.get_by_label(f"Comment on alarm {alarm_id}").fill("limit lowered for the test")
                page.get_by_role("button", name=f"Acknowledge alarm {alarm_id}").click()
                expect(page.get_by_label(f"Comment on alarm {alarm_id}")).to_have_count(0)
            expect(page.locator(".alarm-list")).to_contain_text("No alarm matches.")  # all seen
            page.get_by_label("Acknowledged").select_option("acknowledged")
            page.get_by_role("button", name="Filter").click()
            expect(rows).to_have_count(count)
            expect(rows.first).to_contain_text("tech,")
            expect(rows.first).to_contain_text("limit lowered for the test")
            screenshot(page, "alarms-acknowledged")
        finally:
            context.close()
        assert wait_end(tech, launch(tech, **SHORT))["status"] == "completed"
