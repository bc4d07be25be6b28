// #/console: bench status for everyone; for those who may launch, the test setup, its dry run
// and launch; the bench's limits (editable by an admin).

import { api } from "./api.js";
import { benchStatus } from "./bench-status.js";
import { h, replace } from "./dom.js";
import { dryRun } from "./dryrun.js";
import { clearErrors, showError } from "./form-errors.js";
import { limitsSection } from "./limits.js";
import { go } from "./router.js";
import { setupForm } from "./setup.js";

async function launch(form, body) {
  const run = await api("/runs", { method: "POST", body });
  try {
    await api(`/runs/${run.id}/launch`, { method: "POST" });
  } catch (error) {
    // 409: the bench is busy or its e-stop latched; the sentence says why. Refused by the
    // server, the run never started: it is deleted, so that the run list holds no runs that
    // never ran. Any other failure (no answer, 5xx) leaves it: the bench may be turning.
    if (error.status >= 400 && error.status < 500) {
      await api(`/runs/${run.id}`, { method: "DELETE" }).catch(() => null);
    }
    form.querySelector(".form-message").textContent = `Not launched: ${error.message}`;
    return;
  }
  go(`/live/${run.id}`);
}

function setupSection(catalog, { alive, constants }) {
  const { form, body } = setupForm(catalog, constants);
  const result = h("section", { class: "card dry-run", "aria-live": "polite" });
  result.hidden = true;
  const act = (what) => async () => {
    clearErrors(form);
    for (const b of form.querySelectorAll("button.action")) b.disabled = true;
    try {
      if (what === "dry") {
        result.hidden = false;
        await dryRun(body(), result, { alive, constants });
      } else {
        await launch(form, body());
      }
    } catch (error) {
      if (what === "dry") result.hidden = true;
      showError(form, error);
    } finally {
      for (const b of form.querySelectorAll("button.action")) b.disabled = false;
    }
  };
  form.append(
    h(
      "div",
      { class: "actions" },
      h("button", { type: "button", class: "action secondary", onclick: act("dry") }, "Dry run"),
      h("button", { type: "button", class: "action primary", onclick: act("launch") }, "Launch"),
    ),
    h("p", { class: "form-message", role: "alert" }),
  );
  form.addEventListener("submit", (event) => event.preventDefault());
  return [h("section", { class: "card setup-card" }, h("h2", null, "Test setup"), form), result];
}

export async function consoleView(root, context) {
  const { me, onLeave } = context;
  const [status, stopStatus] = benchStatus();
  onLeave(stopStatus);
  const main = h(
    "div",
    { class: "console-main" },
    h("p", { class: "muted" }, "Loading the setup…"),
  );
  const side = h("div", { class: "console-side" }, status);
  replace(root, h("h1", null, "Console"), h("div", { class: "console" }, side, main));
  const may = (right) => me.rights.includes(right);
  const [benches, vehicles, plans, roads] = await Promise.all(
    may("launch")
      ? ["/benches", "/vehicles", "/plans", "/roads"].map((p) => api(p))
      : [api("/benches")],
  );
  side.append(...benches.map((b) => limitsSection(b, may("admin"))));
  if (may("launch")) {
    replace(main, ...setupSection({ benches, vehicles, plans, roads }, context));
  } else {
    replace(
      main,
      h(
        "section",
        { class: "card" },
        h("h2", null, "Runs"),
        h(
          "p",
          null,
          `Your role (${me.role}) reads runs and reports; setting up and launching tests is for technicians.`,
        ),
        h("p", null, h("a", { href: "#/runs" }, "Find a run and its report")),
      ),
    );
  }
}
