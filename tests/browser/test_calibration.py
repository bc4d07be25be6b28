"""Calibration in a real browser (issue 18): the bench card flags a sensor calibrate soon and
one overdue, and the console's launch is refused naming the overdue one; an admin launches past
it with a reason; a technician records the sensor's calibration on the bench's page."""

from __future__ import annotations

import re

import pytest
from playwright.sync_api import Browser, expect

from tests.api.helpers import wait_end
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


def test_an_admin_launches_past_the_overdue_sensor_and_a_technician_records_its_calibration(
    browser: Browser, service: Service
) -> None:
    """Follows the test above: speed_right is overdue. The admin's Launch is refused, the reason
    field appears, and the launch with a reason goes (audited in the run's settings); then a
    technician records speed_right's calibration on the bench's page, a bad gain first."""
    context, page = log_in(browser, service, "admin")
    try:
        launch = page.get_by_role("button", name="Launch")
        launch.click()
        reason = page.get_by_label("Launch despite the overdue calibration: reason (admin)")
        expect(reason).to_be_visible()
        reason.fill("speed_right checked against the reference on the bench today")
        launch.click()
        expect(page).to_have_url(re.compile(r"#/live/\d+$"))
        run_id = int(page.url.rsplit("/", 1)[-1])
    finally:
        context.close()
    with service.client("admin") as admin:
        assert admin.post(f"/api/v1/runs/{run_id}/abort").status_code == 200
        run = wait_end(admin, run_id)
        assert run["status"] == "aborted"
        detail = admin.get(f"/api/v1/runs/{run_id}").json()
        assert detail["settings"]["calibration_override"].startswith("speed_right checked")

    context, page = log_in(browser, service, "tech")
    try:
        page.locator('.bench [data-field="calibration"]').get_by_role("link").click()
        expect(page.locator("h1")).to_contain_text("Calibration of bench bench-1")
        expect(page.locator('[data-sensor="speed_right"]')).to_have_text("overdue")
        form = page.locator("form.calibration-form")
        form.get_by_label("Sensor").select_option("speed_right")
        form.get_by_label("Certificate").fill("DKD-2026-0117")
        form.get_by_label("Gain").fill("3")
        form.get_by_role("button", name="Add record").click()
        expect(form.locator('[data-loc="gain"] .field-error')).to_contain_text("less than 2")
        form.get_by_label("Gain").fill("1.002")
        form.get_by_role("button", name="Add record").click()
        expect(form.locator(".form-message")).to_contain_text("Recorded: speed_right")
        expect(page.locator('[data-sensor="speed_right"]')).to_have_text("ok")
        expect(page.locator(".calibration-records tbody tr").first).to_contain_text("DKD-2026-0117")
        screenshot(page, "calibration-page")
    finally:
        context.close()
