"""The technician's dashboard in a real browser: log in, set up, dry run, launch the paper plan's
first stop on the twin, watch it live, e-stop it from the keyboard; validation beside its field;
the e-stop without a run; the banner when the bench link is lost."""

from __future__ import annotations

import json
import time

import pytest
from playwright.sync_api import Browser, Page, Route, expect

from tests.api.helpers import launch, wait_end, wait_until
from tests.browser.pages import (
    csp_violations,
    log_in,
    point_counts,
    screenshot,
    wait_for_js,
)
from tests.server import PASSWORDS, Service

pytestmark = pytest.mark.browser

LIVE = "live-plots"  # one figure: torques, chamber torque and T_d, speeds and targets, R, E
TRACES = 13
E_TRACES = 4  # the last traces: E of left, right torque, speed, chamber torque


def test_wrong_password_is_refused_on_the_login_page(browser: Browser, service: Service) -> None:
    context = browser.new_context()
    try:
        page = context.new_page()
        page.goto(f"{service.url}/")
        page.get_by_label("User name").fill("tech")
        page.get_by_label("Password").fill("not the password")
        page.get_by_role("button", name="Log in").click()
        expect(page.locator(".login .form-message")).to_have_text("Wrong user name or password.")
        expect(page.get_by_role("button", name="E-STOP", exact=True)).to_be_hidden()
        screenshot(page, "login")
    finally:
        context.close()


def test_a_session_ended_elsewhere_takes_the_page_back_to_the_login(
    browser: Browser, service: Service
) -> None:
    """A password set by an admin ends the user's sessions: the next request of the open page
    gets 401 and the page shows the login again (api.js `sessionEnded`)."""
    context, page = log_in(browser, service, "tech")
    try:
        with service.client("admin") as admin:
            tech = next(u for u in admin.get("/api/v1/users").json() if u["username"] == "tech")
            same = {"password": PASSWORDS["tech"]}  # the same password: only the sessions end
            assert admin.patch(f"/api/v1/users/{tech['id']}", json=same).status_code == 200
        page.goto(f"{service.url}/#/runs")
        expect(page.get_by_label("User name")).to_be_visible(timeout=15_000)
        expect(page.get_by_role("button", name="E-STOP", exact=True)).to_be_hidden()
    finally:
        context.close()


def test_console_shows_the_bench_and_the_setup(browser: Browser, service: Service) -> None:
    context, page = log_in(browser, service, "tech")
    try:
        expect(page).to_have_url(f"{service.url}/#/console")
        expect(page.locator('.bench [data-field="connected"]')).to_have_text("connected")
        expect(page.locator('.bench [data-field="run"]')).to_have_text("none")
        expect(page.get_by_role("button", name="Launch")).to_be_visible()
        expect(page.get_by_role("button", name="Dry run")).to_be_visible()
        expect(page.get_by_text("Stop 1: horizontal, 1 MPa, 1500 → 0 rpm")).to_be_visible()
        page.get_by_label("Custom stops").check()
        page.get_by_label("Road", exact=True).select_option("lateral")
        expect(page.get_by_label("β lateral slope")).to_have_value("10")
        expect(page.locator(".stop .road-diagram")).to_have_attribute(
            "aria-label", "The vehicle on the road: φ1 0.45 (left), φ2 0.8 (right), α 0°, β 10°"
        )
        screenshot(page, "console")
    finally:
        context.close()


def test_validation_message_shows_beside_its_field(browser: Browser, service: Service) -> None:
    context, page = log_in(browser, service, "tech")
    try:
        page.get_by_label("Custom stops").check()
        page.get_by_label("φ1 (left, low)").fill("0.9")  # above φ2: the server refuses it
        page.get_by_role("button", name="Dry run").click()
        phi = page.locator('[data-loc="plan.steps[1].road.phi"]')
        expect(phi.locator(":scope > .field-error")).to_contain_text("φ1 ≤ φ2")
        expect(phi.locator(":scope > .field-error")).to_be_visible()
        expect(page.locator("form.setup > .form-message")).to_contain_text("see the marked field")
        page.get_by_label("φ1 (left, low)").fill("0.45")
        page.get_by_label("Initial speed").fill("15000")
        page.get_by_role("button", name="Launch").click()
        speed = page.locator('[data-loc="plan.steps[0].speed_rpm"] .field-error')
        expect(speed).to_have_text("expected a number in [1, 3000], got 15000")
        expect(phi.locator(":scope > .field-error")).to_be_empty()
        screenshot(page, "console-validation")
    finally:
        context.close()


def test_blending_thresholds_come_from_the_server_and_are_checked_by_it(
    browser: Browser, service: Service
) -> None:
    context, page = log_in(browser, service, "tech")
    try:
        upper, lower = (
            page.get_by_label("Retarder alone above"),
            page.get_by_label("Mechanical brake alone below"),
        )
        expect(upper).to_have_value("1000")  # paper Section 5.3, from GET /constants
        expect(lower).to_have_value("500")
        lower.fill("1200")
        page.get_by_role("button", name="Dry run").click()
        error = page.locator('[data-loc="blending.mechanical_only_below_rpm"] .field-error')
        expect(error).to_have_text(
            "expected a threshold at or below retarder_only_above_rpm (1000.0), got 1200.0"
        )
    finally:
        context.close()


def test_the_run_takes_its_clock_from_the_form_and_the_report_shows_it(
    browser: Browser, service: Service
) -> None:
    """The twin offers both clocks, lockstep first; pace and seed go with lockstep only."""
    context, page = log_in(browser, service, "tech")
    try:
        labels = ("Clock", "Pace", "Noise seed", "Twin's hardware", "Twin deviations")
        clock, pace, seed, hardware, deviations = (page.get_by_label(name) for name in labels)
        expect(clock).to_have_value("lockstep")
        clock.select_option("realtime")
        for twin_only in (pace, seed, hardware, deviations):
            expect(twin_only).to_be_disabled()
        clock.select_option("lockstep")
        pace.select_option("max")
        seed.fill("42")
        deviations.fill("brake_mu_scale=1.1")
        page.get_by_role("button", name="Dry run").click()
        panel = page.locator(".dry-run")
        expect(panel.locator("h3")).to_contain_text("completed", timeout=60_000)
        with service.client("tech") as client:
            run = client.get("/api/v1/runs").json()["items"][0]
        settings = run["settings"]
        assert (settings["clock"], settings["pace"], settings["seed"]) == ("lockstep", "max", 42)
        assert settings["twin"]["brake_mu_scale"] == 1.1
        deviations.fill("brake_mu_scale=2")
        page.get_by_role("button", name="Launch").click()
        expect(page.locator('[data-loc="twin_set"] .field-error')).to_contain_text("1.5")
        deviations.fill("")
        seed.fill("-1")
        page.get_by_role("button", name="Launch").click()
        expect(page.locator('[data-loc="seed"] .field-error')).to_contain_text("0")
        page.goto(f"{service.url}/#/runs/{run['id']}")
        expect(page.locator(".pairs-table").first).to_contain_text("lockstep (dry run)")
    finally:
        context.close()


def test_dry_run_shows_predicted_torques_and_limit_hits(browser: Browser, service: Service) -> None:
    context, page = log_in(browser, service, "tech")
    try:
        page.get_by_role("button", name="Dry run").click()
        panel = page.locator(".dry-run")
        expect(panel.locator('[data-field="limit-hits"]')).to_be_visible(timeout=60_000)
        expect(panel.locator("h3")).to_contain_text("completed")
        wait_for_js(page, "document.getElementById('dry-run-torque')?.data?.length === 3")
        assert min(point_counts(page, "dry-run-torque")) > 100
        expect(panel.locator("table.table3 tbody tr")).to_have_count(1)
        screenshot(page, "console-dry-run")
    finally:
        context.close()


def _busy_launch(page: Page, service: Service, run_id: int) -> None:
    """A second launch while the run holds the bench: the server's 409 sentence is shown, and
    the run made for it, never started, is gone again."""
    page.goto(f"{service.url}/#/console")
    page.get_by_role("button", name="Launch").click()
    message = page.locator("form.setup > .form-message")
    expect(message).to_contain_text(f"is running run {run_id}; abort it or wait", timeout=20_000)
    expect(message).to_contain_text("Not launched: ")
    with service.client("tech") as client:
        assert client.get("/api/v1/runs").json()["items"][0]["id"] == run_id


def test_launch_watch_live_and_estop_from_the_keyboard(browser: Browser, service: Service) -> None:
    context, page = log_in(browser, service, "tech")
    try:
        page.get_by_role("button", name="Launch").click()
        page.wait_for_url("**/#/live/*")
        run_id = int(page.url.rsplit("/", 1)[1])
        # the live plots receive data: every trace grows while the run goes on
        wait_for_js(
            page, f"document.getElementById('{LIVE}')?.data?.[0]?.x?.length > 20", timeout=60_000
        )
        before = point_counts(page, LIVE)
        assert len(before) == TRACES
        grown = f"document.getElementById('{LIVE}').data.every((t, i) => t.x.length > {before}[i])"
        wait_for_js(page, grown, timeout=30_000)
        expect(page.locator(".progress-text")).to_contain_text("of 3")
        expect(page.locator('[data-field="radius"]')).to_have_text("R: straight")
        # no screenshot while the run goes: on a 2-core machine a full-page capture starves the
        # 1 kHz loop long enough to lose the bench link (20 ms) and abort the run
        _busy_launch(context.new_page(), service, run_id)
        page.bring_to_front()
        page.keyboard.press("Escape")  # the global e-stop key
        expect(page.locator("#estop-status")).to_contain_text(f"run {run_id}: safe state ordered")
        expect(page.locator(".status")).to_have_attribute("data-status", "aborted", timeout=30_000)
        estop = page.locator('.events [data-kind="safe_state"][data-cause="operator"]')
        expect(estop).to_contain_text("e-stop from the operator")
        expect(page.locator(".run-end")).to_contain_text(f"Run {run_id} ended: aborted")
        screenshot(page, "live")
        with service.client("tech") as client:
            assert wait_end(client, run_id)["status"] == "aborted"
        reset_from_the_panel(page, f"run {run_id}")
        assert csp_violations(page) == []  # live plots and the socket under the CSP (issue 15)
    finally:
        context.close()


def reset_from_the_panel(page: Page, latched_by: str) -> None:
    """The latched e-stop shows on every page; a launch is refused; the reset takes a reason."""
    panel = page.locator("#latched")
    expect(panel).to_contain_text("E-stop latched — bench-1")
    expect(panel).to_contain_text(latched_by)
    page.goto(page.url.split("#")[0] + "#/runs")
    expect(panel).to_be_visible()  # on every page
    page.goto(page.url.split("#")[0] + "#/console")
    page.get_by_role("button", name="Launch").click()
    expect(page.locator("form.setup > .form-message")).to_contain_text("its e-stop is latched")
    reason = page.get_by_label("Reason for resetting the e-stop of bench-1")
    reason.fill("ok")
    page.get_by_role("button", name="Reset e-stop").click()
    expect(panel.locator(".form-message")).to_contain_text("at least 3 characters")
    reason.fill("the test's e-stop: bench checked, nobody near it")
    screenshot(page, "estop-latched")
    page.get_by_role("button", name="Reset e-stop").click()
    expect(panel).to_be_hidden()


def test_a_late_joiner_sees_the_recent_e_at_once(browser: Browser, service: Service) -> None:
    """Opened 3 s into the brake, the live view draws E's past from the window message, not
    only the E of the frames that arrive after it. Two stops: the run is still going however
    long a loaded machine takes to open the page (the test aborts it)."""
    context, page = log_in(browser, service, "tech")
    with service.client("tech") as client:
        run_id = launch(client, plan="paper", stops=[1, 2])
        wait_until(client, run_id, lambda r: (r["progress"] or {}).get("step_kind") == "brake")
        time.sleep(3.0)
        try:
            page.goto(f"{service.url}/#/live/{run_id}")
            wait_for_js(
                page, f"document.getElementById('{LIVE}')?.data?.[0]?.x?.length > 0", timeout=30_000
            )
            e_points = page.evaluate(
                f"document.getElementById('{LIVE}').data.slice(-{E_TRACES})"
                ".map(t => t.y.filter(v => v !== null).length)"
            )
        finally:
            context.close()
            client.post(f"/api/v1/runs/{run_id}/abort")
            wait_end(client, run_id)
    assert len(e_points) == E_TRACES
    assert min(e_points[:3]) > 25, e_points  # torques and speed: over 1 s of frames with E


def test_estop_button_without_a_run_tells_the_bench(browser: Browser, service: Service) -> None:
    context, page = log_in(browser, service, "tech")
    try:
        button = page.get_by_role("button", name="E-STOP", exact=True)
        button.focus()
        page.keyboard.press("Enter")  # reachable from the keyboard: a focusable button
        expect(page.locator("#estop-status")).to_contain_text("bench-1: e-stop sent to the bench")
        page.goto(f"{service.url}/#/runs")
        expect(button).to_be_visible()  # on every page
        screenshot(page, "estop-without-run")
        reset_from_the_panel(page, "tech: bench e-stop")
    finally:
        context.close()


def test_a_bench_cards_own_estop_stops_that_bench(browser: Browser, service: Service) -> None:
    """In a lab of benches each card has its e-stop: the bench named on it, latched until reset."""
    context, page = log_in(browser, service, "tech")
    try:
        card = page.locator('.bench[data-bench-id="1"]')
        card.get_by_role("button", name="E-stop bench-1").click()
        expect(page.locator("#estop-status")).to_contain_text("bench-1: e-stop sent to the bench")
        reset_from_the_panel(page, "tech: bench e-stop")
    finally:
        context.close()


def test_banner_when_the_bench_link_is_lost(browser: Browser, service: Service) -> None:
    context, page = log_in(browser, service, "tech")
    try:
        expect(page.locator("#banner")).to_be_hidden()

        def silent_bench(route: Route) -> None:
            benches = route.fetch().json()
            for bench in benches:
                bench["status"].update(connected=False, heartbeat_age_s=12.0, detail="")
            route.fulfill(status=200, content_type="application/json", body=json.dumps(benches))

        page.route("**/api/v1/benches", silent_bench)
        banner = page.locator("#banner")
        expect(banner).to_contain_text("Bench link lost — bench-1: no link to the bench")
        expect(page.locator('.bench [data-field="connected"]')).to_have_text("not connected")
        screenshot(page, "banner-link-lost")
        page.unroute("**/api/v1/benches")
        expect(banner).to_be_hidden()
    finally:
        context.close()


def test_runs_queued_from_the_setup_wait_move_and_go_in_the_queue_panel(
    browser: Browser, service: Service
) -> None:
    """On a latched bench two queued runs wait and say why; the second moves up; both are
    removed (their runs stay created, and are deleted here)."""
    with service.client("tech") as client:
        assert client.post("/api/v1/benches/1/estop").status_code == 200
        context, page = log_in(browser, service, "tech")
        try:
            message = page.locator("form.setup > .form-message")
            runs = []
            for place in (1, 2):
                page.get_by_role("button", name="Queue", exact=True).click()
                expect(message).to_contain_text(f"place {place}, for bench-1")
                runs.append(int(message.inner_text().split("run ")[1].split(",")[0]))
            rows = page.locator(".queue-table tbody tr")
            expect(rows).to_have_count(2)
            expect(rows.first).to_contain_text("bench bench-1: its e-stop is latched")
            expect(rows.first).to_contain_text("when an operator clears the bench")
            page.get_by_role("button", name=f"Move run {runs[1]} up").click()
            expect(rows.first).to_contain_text(f"run {runs[1]}")
            screenshot(page, "run-queue")
            for run_id in runs:
                page.get_by_role("button", name=f"Remove run {run_id} from the queue").click()
            expect(page.locator(".queue")).to_contain_text("No run is queued.")
            for run_id in runs:
                assert client.get(f"/api/v1/runs/{run_id}").json()["status"] == "created"
                assert client.delete(f"/api/v1/runs/{run_id}").status_code == 204
            reset_from_the_panel(page, "tech: bench e-stop")
        finally:
            context.close()
