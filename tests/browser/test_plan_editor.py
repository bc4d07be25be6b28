"""The plan editor in a real browser (issue 18): a plan built from steps, saved as version 1;
edited (steps duplicated, moved and deleted), a fault shown beside its field by the server's own
check and fixed; previewed by a dry run with its predicted torques; saved as version 2, diffed
with version 1, and launched from the console to its end. The paper's plan opens read only."""

from __future__ import annotations

import re

import pytest
from playwright.sync_api import Browser, Page, expect

from tests.api.helpers import wait_end
from tests.browser.pages import log_in, point_counts, screenshot, wait_for_js
from tests.server import Service

pytestmark = pytest.mark.browser

NAME = "short editor plan"


def step(page: Page, n: int):  # type: ignore[no-untyped-def]
    return page.locator(f'.plan-step[data-step="{n}"]')


def kinds(page: Page) -> list[str]:
    return page.locator(".plan-step select[name=kind]").evaluate_all("s => s.map(x => x.value)")


def build_version_1(page: Page) -> None:
    """A new plan of one short stop, from the three steps a new plan starts with, saved."""
    page.get_by_role("link", name="Plans").click()
    page.get_by_role("button", name="New plan").click()
    page.get_by_label("Plan name").fill(NAME)
    assert kinds(page) == ["spin_up", "brake", "wait"]
    step(page, 1).get_by_label("Speed", exact=True).fill("600")
    step(page, 1).get_by_label("Settled for").fill("0.2")
    step(page, 2).get_by_label("Brake pressure").fill("2")
    step(page, 3).get_by_label("Duration").fill("0.2")
    page.get_by_role("button", name="Save").click()
    expect(page.locator(".plan-editor .form-message")).to_have_text(f"Saved: {NAME} version 1.")


def preview(page: Page) -> None:
    """The dry run of the unsaved plan: completed, no limit hit, three torque traces."""
    page.get_by_role("button", name="Preview (dry run)").click()
    panel = page.locator(".dry-run")
    expect(panel.locator("h3")).to_contain_text("completed", timeout=60_000)
    expect(panel.locator('[data-field="limit-hits"]')).to_contain_text("No limit hit")
    wait_for_js(page, "(document.getElementById('dry-run-torque').data || []).length === 3")
    assert all(n > 10 for n in point_counts(page, "dry-run-torque"))


def test_a_plan_built_previewed_saved_as_version_2_and_run(
    browser: Browser, service: Service
) -> None:
    context, page = log_in(browser, service, "tech")
    try:
        build_version_1(page)
        message = page.locator(".plan-editor .form-message")
        page.get_by_role("button", name="Duplicate step 3").click()
        page.get_by_role("button", name="Move step 3 up").click()
        assert kinds(page) == ["spin_up", "wait", "brake", "wait"]
        page.get_by_role("button", name="Move step 2 down").click()
        page.get_by_role("button", name="Delete step 4").click()
        assert kinds(page) == ["spin_up", "brake", "wait"]

        step(page, 2).get_by_label("Brake pressure").fill("11")
        pressure = page.locator('[data-loc="steps[1].pressure_mpa"]')
        expect(pressure.locator(".field-error")).to_have_text(
            "expected a number in [0, 10], got 11"
        )
        expect(pressure.locator("input")).to_have_attribute("aria-invalid", "true")
        screenshot(page, "plan-editor-fault")
        step(page, 2).get_by_label("Brake pressure").fill("3")
        expect(pressure.locator(".field-error")).to_be_empty()
        expect(message).to_have_text("Checked by the server: 3 steps, 1 stop.")

        preview(page)

        page.get_by_role("button", name="Save").click()
        expect(message).to_have_text(f"Saved: {NAME} version 2.")
        expect(page.locator(".versions-table tbody tr")).to_have_count(2)
        page.get_by_role("button", name="Diff version 2 with previous").click()
        expect(page.locator(".plan-diff")).to_contain_text(
            "Step 2 (brake) changed: pressure_mpa 2 → 3"
        )
        screenshot(page, "plan-editor")

        page.locator(".plans-table tr", has_text=NAME).get_by_role("link", name="Launch").click()
        expect(page.get_by_label("A saved plan")).to_be_checked()
        expect(page.get_by_label("Saved plan", exact=True)).to_have_value(NAME)
        page.get_by_label("Pace").select_option("max")
        page.get_by_role("button", name="Launch").click()
        expect(page).to_have_url(re.compile(r"#/live/\d+$"))
        run_id = int(page.url.rsplit("/", 1)[1])
    finally:
        context.close()
    with service.client("tech") as tech:
        run = wait_end(tech, run_id)
    assert run["status"] == "completed", run
    assert run["plan_name"] == NAME and run["settings"]["plan_version"] == 2
    assert run["plan"]["steps"][1]["pressure_mpa"] == 3.0


def test_the_paper_plan_opens_read_only_and_copies_to_an_editable_plan(
    browser: Browser, service: Service
) -> None:
    context, page = log_in(browser, service, "tech")
    try:
        page.goto(f"{service.url}/#/plans/paper")
        expect(page.get_by_role("heading", name="paper: built in, read only")).to_be_visible()
        expect(page.locator(".plan-step")).to_have_count(27)
        expect(step(page, 2).get_by_label("Brake pressure")).to_be_disabled()
        expect(page.get_by_role("button", name="Save")).to_have_count(0)
        expect(page.get_by_role("button", name="Delete step 1")).to_be_hidden()
        page.get_by_role("button", name="Make an editable copy").click()
        expect(page.get_by_label("Plan name")).to_have_value("paper copy")
        expect(step(page, 2).get_by_label("Brake pressure")).to_be_enabled()
        page.get_by_role("button", name="Save").click()
        expect(page.locator(".plan-editor .form-message")).to_have_text(
            "Saved: paper copy version 1."
        )
    finally:
        context.close()
