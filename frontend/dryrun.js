// A dry run before launch: a POST /runs body against the twin's model, unpaced (POST /runs with
// dry_run, then launch); once it ends, its predicted torques and the limits it would hit. The
// console's setup and the plan editor's preview (an unsaved plan, inline) both show it here.

import { api } from "./api.js";
import { h, replace } from "./dom.js";
import { num, seconds } from "./format.js";
import { CONFIG, layout, line, loadPlotly } from "./plots.js";
import { table3 } from "./table3.js";

const POLL_MS = 500;
const POINTS = 1000;
const TORQUES = ["brake_torque_nm_left", "brake_torque_nm_right", "transfer_torque_nm"];

const sleep = (ms) => new Promise((resolve) => setTimeout(resolve, ms));

async function untilEnded(id, panel, alive) {
  for (;;) {
    const run = await api(`/runs/${id}`);
    if (!["created", "running"].includes(run.status) || !alive()) return run;
    const p = run.progress;
    replace(
      panel,
      h(
        "p",
        { class: "muted" },
        p && p.step
          ? `Dry run ${id}: step ${p.step} of ${p.steps} (${p.step_kind}), ${num(p.elapsed_s, 1)} s simulated, about ${seconds(p.remaining_s)} left`
          : `Dry run ${id}: starting…`,
      ),
    );
    await sleep(POLL_MS);
  }
}

async function torquePlot(id, div) {
  const [Plotly, data] = await Promise.all([
    loadPlotly(),
    api(`/runs/${id}/data`, { query: { points: POINTS, channels: TORQUES.join(",") } }),
  ]);
  const c = data.channels;
  await Plotly.newPlot(
    div,
    [
      line("left brake torque", data.t_s, c.brake_torque_nm_left),
      line("right brake torque", data.t_s, c.brake_torque_nm_right),
      line("T_d (model)", data.t_s, c.transfer_torque_nm, "dash"),
    ],
    layout("Predicted torques", "N·m"),
    CONFIG,
  );
}

function limitHits(alarms) {
  if (!alarms.length)
    return h(
      "p",
      { class: "good", dataset: { field: "limit-hits" } },
      "No limit hit: none of the bench's limits would trip.",
    );
  return h(
    "ul",
    { class: "alarms", dataset: { field: "limit-hits" } },
    alarms.map((a) => h("li", null, `${num(a.t_s, 3)} s ${a.cause}: ${a.detail}`)),
  );
}

/** Run the dry run of `body` into `panel`; `alive()` false stops following it (page left). */
export async function dryRun(body, panel, { alive, constants }) {
  replace(panel, h("p", { class: "muted" }, "Dry run: creating…"));
  const created = await api("/runs", { method: "POST", body: { ...body, dry_run: true } });
  await api(`/runs/${created.id}/launch`, { method: "POST" });
  const run = await untilEnded(created.id, panel, alive);
  if (!alive()) return;
  const alarms = await api(`/runs/${run.id}/events`, { query: { kind: "alarm" } });
  const plot = h("div", { class: "plot", id: "dry-run-torque" });
  replace(
    panel,
    h(
      "h3",
      null,
      `Dry run ${run.id}: ${run.status}`,
      run.outcome_detail ? ` (${run.outcome_detail})` : "",
    ),
    h("h4", null, "Limit hits"),
    limitHits(alarms),
    plot,
    h("h4", null, "Predicted Table 3"),
    table3(run.results, constants),
    h("p", null, h("a", { href: `#/runs/${run.id}` }, `Full report of dry run ${run.id}`)),
  );
  await torquePlot(run.id, plot);
}
