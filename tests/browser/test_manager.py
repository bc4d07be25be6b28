"""The manager's dashboard in a real browser: no launch control, the run list with filters and
pages, a finished run's report with its Table 3 table, the MDF4 download, two runs compared."""

from __future__ import annotations

from collections.abc import Iterator

import pytest
from playwright.sync_api import Browser, expect

from tests.api.helpers import wait_end
from tests.browser.pages import (
    csp_violations,
    log_in,
    point_counts,
    screenshot,
    wait_for_js,
)
from tests.server import Service

pytestmark = pytest.mark.browser

MDF_MAGIC = b"MDF     "


@pytest.fixture(scope="module")
def finished(service: Service) -> Iterator[list[int]]:
    """Two finished runs: dry runs of the paper plan's first and seventh stop (the twin's model,
    unpaced), one after the other: a user has one dry run at a time (Caps.dry_runs_per_user)."""
    with service.client("tech") as client:
        ids = []
        for stop in (1, 7):
            body = {"plan": "paper", "stops": [stop], "dry_run": True}
            r = client.post("/api/v1/runs", json=body)
            assert r.status_code == 201, r.text
            ids.append(r.json()["id"])
            launched = client.post(f"/api/v1/runs/{ids[-1]}/launch")
            assert launched.status_code == 202, launched.text
            assert wait_end(client, ids[-1])["status"] == "completed"
    yield ids


def test_manager_sees_no_launch_control(browser: Browser, service: Service) -> None:
    context, page = log_in(browser, service, "boss")
    try:
        expect(page).to_have_url(f"{service.url}/#/runs")
        page.get_by_role("link", name="Console").click()
        expect(page.locator('.bench [data-field="connected"]')).to_have_text("connected")
        role_note = page.get_by_text("setting up and launching tests is for technicians")
        expect(role_note).to_be_visible()
        for name in ("Launch", "Dry run", "Save limits"):
            expect(page.get_by_role("button", name=name)).to_have_count(0)
        expect(page.get_by_role("button", name="E-STOP", exact=True)).to_be_visible()
        screenshot(page, "console-manager")
        answer = page.request.post(
            f"{service.url}/api/v1/runs", data={"plan": "paper"}, headers={"Origin": service.url}
        )
        assert answer.status == 403  # the server refuses it anyway: a manager may not launch
        assert "role" in answer.json()["detail"]
    finally:
        context.close()


def test_run_list_filters_and_pages(
    browser: Browser, service: Service, finished: list[int]
) -> None:
    context, page = log_in(browser, service, "boss")
    try:
        rows = page.locator("table.runs tbody tr")
        expect(rows).to_have_count(2)
        expect(page.locator('[data-field="range"]')).to_have_text("1–2 of 2")
        page.get_by_label("Road").select_option("lateral")
        page.get_by_role("button", name="Filter").click()
        expect(page).to_have_url(f"{service.url}/#/runs?road=lateral")
        expect(rows).to_have_count(1)
        expect(rows.first).to_have_attribute("data-run-id", str(finished[1]))
        page.get_by_label("Verdict").select_option("fail")
        page.get_by_role("button", name="Filter").click()
        expect(page.get_by_text("No run matches.")).to_be_visible()
        page.get_by_role("button", name="Clear").click()
        expect(rows).to_have_count(2)
        page.get_by_label("Operator").fill("tech")
        page.get_by_label("Kind").select_option("dry_run")
        page.get_by_label("Since").fill("2000-01-01")
        page.get_by_role("button", name="Filter").click()
        expect(rows).to_have_count(2)
        expect(page.get_by_role("button", name="Older →")).to_be_disabled()
        screenshot(page, "runs")
    finally:
        context.close()


def test_report_has_table3_and_downloads_mdf4(
    browser: Browser, service: Service, finished: list[int]
) -> None:
    run_id = finished[0]
    context, page = log_in(browser, service, "boss")
    try:
        page.get_by_role("link", name=f"Run {run_id}", exact=True).click()
        expect(page).to_have_url(f"{service.url}/#/runs/{run_id}")
        table = page.locator("table.table3")
        expect(table.locator("caption")).to_contain_text("the paper's Table 3 figure")
        cells = table.locator("tbody tr").first.locator("td")
        expect(cells.nth(1)).to_have_text("horizontal")
        for channel in ("left_torque", "right_torque", "speed"):
            cell = table.locator(f'td[data-channel="{channel}"]')
            expect(cell.locator(".pass")).to_have_text("pass")
            expect(cell.locator(".paper")).to_contain_text("paper")
        chamber = table.locator('td[data-channel="chamber_torque"] .difference')
        expect(chamber).to_contain_text("N·m")  # T_d ≈ 0 at 1 MPa: in N·m, not as E
        expect(page.locator('[data-field="verdict"]')).to_have_text("pass")
        expect(page.locator(".events-table")).to_contain_text("plan complete")
        basis = page.locator("table.basis tbody tr")
        expect(basis).to_have_count(1)
        expect(basis.locator("td").nth(2)).to_have_text("1.0 ms")  # lockstep: one period
        expect(page.locator("table.fidelity tbody tr")).to_have_count(1)
        truth = page.get_by_role("heading", name="The twin's truth")
        expect(truth).to_be_visible()
        expect(page.locator("body")).to_contain_text("brake_mu_scale")
        wait_for_js(page, "document.getElementById('report-speed')?.data?.length === 4")
        wait_for_js(page, "document.getElementById('fig-27')?.data?.length === 4")
        expect(page.get_by_text("its meter carries one brake's whole torque")).to_be_visible()
        assert min(point_counts(page, "report-torque")) > 100
        with page.expect_download() as download:
            page.get_by_role("link", name="Download MDF4").click()
        assert download.value.suggested_filename == f"run-{run_id}.mf4"
        with open(download.value.path(), "rb") as mf4:
            assert mf4.read(8) == MDF_MAGIC
        screenshot(page, "report")
        page.emulate_media(media="print")
        expect(page.get_by_role("button", name="E-STOP", exact=True)).to_be_hidden()  # not on paper
        expect(page.get_by_role("link", name="Download MDF4")).to_be_hidden()
        expect(table).to_be_visible()
        screenshot(page, "report-print")
        assert csp_violations(page) == []  # the report's views work under the CSP (issue 15)
    finally:
        context.close()


def test_two_runs_compared(browser: Browser, service: Service, finished: list[int]) -> None:
    context, page = log_in(browser, service, "boss")
    try:
        for run_id in finished:
            page.get_by_label(f"Compare run {run_id}").check()
        page.get_by_role("button", name="Compare the ticked runs (2)").click()
        ids = ",".join(str(i) for i in finished)
        expect(page).to_have_url(f"{service.url}/#/compare?ids={ids.replace(',', '%2C')}")
        wait_for_js(page, "document.getElementById('compare-speed_rpm_left')?.data?.length === 2")
        assert min(point_counts(page, "compare-speed_rpm_left")) > 100
        expect(page.locator(".compare-tables table.table3")).to_have_count(2)
        screenshot(page, "compare")
    finally:
        context.close()
