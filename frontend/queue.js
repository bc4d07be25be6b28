// The run queue on the console: place, run, plan, owner, bench, estimated start and why each
// entry waits. The caller's own entries (an admin's: all) move up, down and out; the server
// decides (a technician never moves an entry past someone else's) and says why when it refuses.

import { api } from "./api.js";
import { h, replace, table } from "./dom.js";
import { seconds } from "./format.js";

/** The queue changes when a bench frees (the scheduler looks every 0.5 s): a look every 2 s. */
const POLL_MS = 2000;

function where(entry) {
  return entry.bench_name ?? `any ${entry.kind} bench`;
}

function start(entry) {
  if (entry.estimated_start_s === null) return "when an operator clears the bench";
  return entry.estimated_start_s < 1 ? "now" : `in ${seconds(entry.estimated_start_s)}`;
}

/** Whether the caller may move and remove the entry (the server's Principal.owns). */
function mine(me, entry) {
  return me.rights.includes("admin") || entry.owner.split(":")[0] === me.username;
}

function controls(entry, count, change) {
  const button = (label, aria, onclick, disabled = false) =>
    h(
      "button",
      { type: "button", class: "secondary small", "aria-label": aria, onclick, disabled },
      label,
    );
  const run = `run ${entry.run_id}`;
  return h(
    "span",
    { class: "queue-actions" },
    button("↑", `Move ${run} up`, () => change(entry, entry.position - 1), entry.position === 1),
    button(
      "↓",
      `Move ${run} down`,
      () => change(entry, entry.position + 1),
      entry.position === count,
    ),
    button("Remove", `Remove ${run} from the queue`, () => change(entry, null)),
  );
}

function rows(entries, me, change) {
  return entries.map((entry) => [
    String(entry.position),
    h("a", { href: `#/runs/${entry.run_id}` }, `run ${entry.run_id}`),
    entry.plan_name,
    entry.owner,
    where(entry),
    start(entry),
    entry.waiting || "—",
    mine(me, entry) ? controls(entry, entries.length, change) : "",
  ]);
}

/**
 * [section, refresh, stop]: the queue, polled while the console is shown.
 * @param {{username: string, rights: string[]}} me
 */
export function queueSection(me) {
  const list = h("div", { class: "queue-list" }, h("p", { class: "muted" }, "Loading the queue…"));
  const message = h("p", { class: "form-message", role: "alert" });
  const section = h("section", { class: "card queue" }, h("h2", null, "Run queue"), list, message);
  let timer = null;
  const change = async (entry, position) => {
    message.textContent = "";
    try {
      if (position === null) await api(`/queue/${entry.id}`, { method: "DELETE" });
      else await api(`/queue/${entry.id}`, { method: "PATCH", body: { position } });
    } catch (error) {
      message.textContent = error.message;
    }
    refresh();
  };
  const draw = (entries) =>
    replace(
      list,
      entries.length
        ? table(
            "queue-table",
            ["#", "Run", "Plan", "Owner", "Bench", "Starts", "Waiting for", ""],
            rows(entries, me, change),
          )
        : h("p", { class: "muted" }, "No run is queued."),
    );
  const refresh = async () => {
    clearTimeout(timer);
    try {
      draw((await api("/queue")).items);
    } catch (error) {
      if (error.status !== 401) message.textContent = `The queue is unavailable — ${error.message}`;
    }
    if (timer !== -1) timer = setTimeout(refresh, POLL_MS);
  };
  const stop = () => {
    clearTimeout(timer);
    timer = -1;
  };
  refresh();
  return [section, refresh, stop];
}
