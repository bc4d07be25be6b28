"""Calibration in a real browser (issue 18): the bench card flags a sensor calibrate soon and
one overdue, and the console's launch is refused naming the overdue one."""

from __future__ import annotations

import pytest
from playwright.sync_api import Browser, expect

from tests.api.test_calibration import record_body
from tests.browser.pages import log_in, screenshot
from tests.server import Service

pytestmark = pytest.mark.browser


def test_the_bench_card_flags_calibration_and_an_overdue_sensor_refuses_the_launch(
    browser: Browser, service: Service
) -> None:
    with service.client("tech") as tech:
        url = "/api/v1/benches/1/calibration"
        assert tech.post(url, json=record_body("pressure_left", 95, 5)).status_code == 201
        assert tech.post(url, json=record_body("speed_right", 400, -1)).status_code == 201
    context, page = log_in(browser, service, "tech")
    try:
        flag = page.locator('.bench [data-field="calibration"]')
        expect(flag).to_contain_text("overdue: speed_right; calibrate soon: pressure_left")
        expect(flag).to_contain_text("7 not calibrated")
        expect(flag).to_have_class("bad")
        page.get_by_role("button", name="Launch").click()
        message = page.locator("form.setup > .form-message")
        expect(message).to_contain_text("overdue for calibration: speed_right")
        screenshot(page, "calibration-overdue")
    finally:
        context.close()
