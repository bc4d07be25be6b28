// #/runs: the run list, newest first, with filters and pages (GET /runs); the filters live in
// the hash (#/runs?road=lateral&offset=20) so a list can be linked. Ticked runs compare.

import { api } from "./api.js";
import { h, replace } from "./dom.js";
import { dateTime, text } from "./format.js";
import { clearErrors, showError } from "./form-errors.js";
import { go } from "./router.js";

const PAGE = 20;
const MAX_COMPARE = 8;
const STATUSES = ["created", "running", "completed", "aborted", "failed", "interrupted"];
const ROADS = ["horizontal", "longitudinal", "lateral", "combined"];
const FILTERS = ["since", "until", "bench_id", "road", "verdict", "operator", "status", "kind"];

/** A date (yyyy-mm-dd, local) as the instant its day begins, `days` later. */
function dayStart(date, days = 0) {
  if (!date) return undefined;
  const d = new Date(`${date}T00:00:00`);
  d.setDate(d.getDate() + days);
  return d.toISOString();
}

function filterField(label, name, control) {
  return h(
    "div",
    { class: "field", dataset: { loc: name } },
    h("label", { for: `filter-${name}` }, label),
    control,
    h("span", { class: "field-error", "aria-live": "polite" }),
  );
}

function choice(name, options, value) {
  return h(
    "select",
    { id: `filter-${name}`, name },
    h("option", { value: "" }, "any"),
    options.map(([v, t]) => h("option", { value: v, selected: String(v) === value }, t)),
  );
}

function filterForm(query, benches) {
  const get = (name) => query.get(name) || "";
  const form = h(
    "form",
    { class: "filters no-print", "aria-label": "Filters" },
    filterField(
      "Since",
      "since",
      h("input", { id: "filter-since", name: "since", type: "date", value: get("since") }),
    ),
    filterField(
      "Until",
      "until",
      h("input", { id: "filter-until", name: "until", type: "date", value: get("until") }),
    ),
    filterField(
      "Bench",
      "bench_id",
      choice(
        "bench_id",
        benches.map((b) => [b.id, b.name]),
        get("bench_id"),
      ),
    ),
    filterField(
      "Road",
      "road",
      choice(
        "road",
        ROADS.map((r) => [r, r]),
        get("road"),
      ),
    ),
    filterField(
      "Verdict",
      "verdict",
      choice(
        "verdict",
        [
          ["pass", "pass"],
          ["fail", "fail"],
          ["incomplete", "incomplete"],
          ["no verdict", "no verdict"],
        ],
        get("verdict"),
      ),
    ),
    filterField(
      "Operator",
      "operator",
      h("input", {
        id: "filter-operator",
        name: "operator",
        value: get("operator"),
        maxlength: 64,
      }),
    ),
    filterField(
      "Status",
      "status",
      choice(
        "status",
        STATUSES.map((s) => [s, s]),
        get("status"),
      ),
    ),
    filterField(
      "Kind",
      "kind",
      choice(
        "kind",
        [
          ["bench", "bench"],
          ["dry_run", "dry run"],
        ],
        get("kind"),
      ),
    ),
    h(
      "div",
      { class: "actions" },
      h("button", { type: "submit", class: "primary" }, "Filter"),
      h("button", { type: "button", class: "secondary", onclick: () => go("/runs") }, "Clear"),
    ),
    h("p", { class: "form-message", role: "alert" }),
  );
  form.addEventListener("submit", (event) => {
    event.preventDefault();
    go(
      "/runs",
      Object.fromEntries(FILTERS.map((name) => [name, form.elements[name].value.trim()])),
    );
  });
  return form;
}

/** One run's row; `benchNames` by id (a lab of benches: which bench ran it). */
function row(run, selected, onTick, benchNames) {
  const live = run.status === "running";
  return h(
    "tr",
    { dataset: { runId: run.id } },
    h(
      "td",
      null,
      h("input", {
        type: "checkbox",
        "aria-label": `Compare run ${run.id}`,
        checked: selected.has(run.id),
        onchange: (e) => onTick(run.id, e.target.checked),
      }),
    ),
    h(
      "td",
      null,
      h("a", { href: `#/runs/${run.id}` }, `Run ${run.id}`),
      live ? [" ", h("a", { href: `#/live/${run.id}`, class: "live-link" }, "live")] : null,
    ),
    h("td", null, dateTime(run.created_at)),
    h("td", null, run.plan_name),
    h("td", null, run.roads.join(", ")),
    h(
      "td",
      { dataset: { field: "bench" } },
      run.kind === "dry_run" ? "dry run" : benchNames.get(run.bench_id) || `bench ${run.bench_id}`,
    ),
    h("td", null, run.status),
    h(
      "td",
      { class: run.verdict === "pass" ? "pass" : run.verdict === "fail" ? "fail" : "" },
      text(run.verdict),
    ),
    h("td", null, run.operator),
    h("td", { class: "number" }, String(run.samples)),
  );
}

export async function runsView(root, { query }) {
  const offset = Number(query.get("offset")) || 0;
  const benches = await api("/benches");
  const benchNames = new Map(benches.map((b) => [b.id, b.name]));
  const form = filterForm(query, benches);
  const params = Object.fromEntries(FILTERS.map((name) => [name, query.get(name) || undefined]));
  params.since = dayStart(params.since);
  params.until = dayStart(params.until, 1);
  const selected = new Set();
  const compare = h(
    "button",
    {
      type: "button",
      class: "primary",
      disabled: true,
      onclick: () => go("/compare", { ids: [...selected].join(",") }),
    },
    "Compare the ticked runs",
  );
  const onTick = (id, on) => {
    if (on) selected.add(id);
    else selected.delete(id);
    compare.disabled = selected.size < 2 || selected.size > MAX_COMPARE;
    compare.textContent = `Compare the ticked runs (${selected.size})`;
  };
  const list = h("div", { class: "run-list" }, h("p", { class: "muted" }, "Loading…"));
  replace(root, h("h1", null, "Runs and reports"), form, list);
  let page;
  try {
    page = await api("/runs", { query: { ...params, limit: PAGE, offset } });
  } catch (error) {
    clearErrors(form);
    showError(form, error);
    replace(list);
    return;
  }
  const pageLink = (to, label, enabled) =>
    h(
      "button",
      {
        type: "button",
        class: "secondary",
        disabled: !enabled,
        onclick: () => go("/runs", { ...Object.fromEntries(query), offset: to }),
      },
      label,
    );
  const first = page.total ? offset + 1 : 0;
  replace(
    list,
    h(
      "table",
      { class: "runs" },
      h(
        "thead",
        null,
        h(
          "tr",
          null,
          [
            "",
            "Run",
            "Created",
            "Plan",
            "Roads",
            "Bench",
            "Status",
            "Verdict",
            "Operator",
            "Samples",
          ].map((t) => h("th", null, t)),
        ),
      ),
      h(
        "tbody",
        null,
        page.items.map((run) => row(run, selected, onTick, benchNames)),
      ),
    ),
    page.items.length ? null : h("p", { class: "muted" }, "No run matches."),
    h(
      "div",
      { class: "pager no-print" },
      pageLink(Math.max(0, offset - PAGE), "← Newer", offset > 0),
      h(
        "span",
        { dataset: { field: "range" } },
        `${first}–${offset + page.items.length} of ${page.total}`,
      ),
      pageLink(offset + PAGE, "Older →", offset + PAGE < page.total),
      compare,
    ),
  );
}
