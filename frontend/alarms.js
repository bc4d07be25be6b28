// #/alarms: the alarm history (GET /alarms), filtered by bench, run, state, acknowledgement,
// level and day, the filters in the hash so a list can be linked and printed. An alarm nobody has
// acknowledged has a comment field and an Acknowledge button (technicians, admins): a critical
// one holds its bench's next launch until then.

import { api } from "./api.js";
import { h, replace, table } from "./dom.js";
import { dateTime, num } from "./format.js";
import { go } from "./router.js";

const FILTERS = {
  bench_id: [],
  run_id: [],
  state: [
    ["active", "active"],
    ["ended", "ended"],
  ],
  ack: [
    ["unacknowledged", "unacknowledged"],
    ["acknowledged", "acknowledged"],
  ],
  level: [
    ["critical", "critical"],
    ["warning", "warning"],
  ],
};
const DAYS = { since: "From (day)", until: "Before (day)" };
const LABELS = {
  bench_id: "Bench",
  run_id: "Run",
  state: "State",
  ack: "Acknowledged",
  level: "Level",
};

function filterForm(query, benches) {
  const field = (name) => {
    const options = name === "bench_id" ? benches.map((b) => [b.id, b.name]) : FILTERS[name];
    const value = query.get(name) ?? "";
    const control =
      name === "run_id"
        ? h("input", { id: `alarm-${name}`, name, type: "number", min: 1, value })
        : h(
            "select",
            { id: `alarm-${name}`, name },
            h("option", { value: "" }, "any"),
            options.map(([v, t]) => h("option", { value: v, selected: String(v) === value }, t)),
          );
    return h(
      "div",
      { class: "field" },
      h("label", { for: `alarm-${name}` }, LABELS[name]),
      control,
    );
  };
  const day = (name) =>
    h(
      "div",
      { class: "field" },
      h("label", { for: `alarm-${name}` }, DAYS[name]),
      h("input", { id: `alarm-${name}`, name, type: "date", value: query.get(name) ?? "" }),
    );
  const form = h(
    "form",
    { class: "filters", "aria-label": "Alarm filters" },
    Object.keys(FILTERS).map(field),
    Object.keys(DAYS).map(day),
    h("button", { type: "submit", class: "secondary" }, "Filter"),
  );
  form.addEventListener("submit", (event) => {
    event.preventDefault();
    go("/alarms", Object.fromEntries(new FormData(form)));
  });
  return form;
}

function acknowledgement(alarm, mayAck, refresh) {
  if (alarm.acked_at) {
    return `${alarm.acked_by}, ${dateTime(alarm.acked_at)}: ${alarm.ack_comment}`;
  }
  if (!mayAck) return h("span", { class: alarm.level === "critical" ? "bad" : "" }, "not yet");
  const comment = h("input", {
    type: "text",
    name: "comment",
    placeholder: "what was found and done",
    "aria-label": `Comment on alarm ${alarm.id}`,
  });
  const message = h("span", { class: "field-error", role: "alert" });
  const ack = async () => {
    try {
      await api(`/alarms/${alarm.id}/ack`, { method: "POST", body: { comment: comment.value } });
      refresh();
    } catch (error) {
      message.textContent = error.message;
    }
  };
  const button = h(
    "button",
    {
      type: "button",
      class: "secondary small",
      onclick: ack,
      "aria-label": `Acknowledge alarm ${alarm.id}`,
    },
    "Acknowledge",
  );
  return h("span", { class: "ack" }, comment, button, message);
}

function rows(alarms, benches, mayAck, refresh) {
  const names = new Map(benches.map((b) => [b.id, b.name]));
  return alarms.map((a) => [
    h("span", { class: a.level === "critical" ? "bad" : "warn" }, a.level),
    names.get(a.bench_id) ?? String(a.bench_id),
    h("a", { href: `#/runs/${a.run_id}` }, `run ${a.run_id}`),
    `${a.name}: ${a.channel}`,
    `${num(a.value)} ${a.unit}`,
    `${a.bound} ${a.unit}`,
    `${dateTime(a.started_at)} (${num(a.start_t_s, 2)} s)`,
    a.end_t_s === null ? "active" : `${num(a.end_t_s, 2)} s`,
    acknowledgement(a, mayAck, refresh),
  ]);
}

export async function alarmsView(root, { me, query }) {
  const benches = await api("/benches");
  const list = h("div", { class: "alarm-list" }, h("p", { class: "muted" }, "Loading alarms…"));
  replace(root, h("h1", null, "Alarms"), filterForm(query, benches), list);
  const refresh = async () => {
    const page = await api("/alarms", { query: Object.fromEntries(query) });
    replace(
      list,
      h("p", { class: "muted" }, `${page.total} alarm${page.total === 1 ? "" : "s"}`),
      page.items.length
        ? table(
            "alarms-table",
            [
              "Level",
              "Bench",
              "Run",
              "Limit: channel",
              "Value",
              "Limit",
              "Start",
              "End",
              "Acknowledged",
            ],
            rows(page.items, benches, me.rights.includes("launch"), refresh),
          )
        : h("p", null, "No alarm matches."),
    );
  };
  await refresh();
}
