// #/runs/ID: a run's report — verdict, the Table 3 style table, plots, the paper's Figs. 26–28,
// configuration, events, loop and bus figures; downloads (CSV, MDF4, the self-contained HTML
// report); printable.

import { api, apiUrl } from "./api.js";
import { h, replace, table } from "./dom.js";
import { clockOf, dateTime, text } from "./format.js";
import { drawnRadius } from "./live-plots.js";
import { CONFIG, layout, line, loadPlotly } from "./plots.js";
import { go } from "./router.js";
import { attributions, basisTable, fidelityTable, truthOf } from "./stop-basis.js";
import { table3 } from "./table3.js";

const POINTS = 2000;
/**
 * As backend analysis/report.py PLOTS: id, title, unit, channels (dashed: reference, target).
 * @type {Array<[string, string, string, string[]]>}
 */
const PLOTS = [
  ["report-torque", "Brake torques", "N·m", ["brake_torque_nm_left", "brake_torque_nm_right"]],
  [
    "report-chamber",
    "Chamber torque and the model's transfer torque T_d",
    "N·m",
    ["chamber_torque_nm", "transfer_torque_nm"],
  ],
  [
    "report-speed",
    "Spindle speeds and their targets",
    "rpm",
    ["speed_rpm_left", "speed_rpm_right", "target_rpm_left", "target_rpm_right"],
  ],
  ["report-radius", "Turning radius R (straight: not drawn)", "m", ["radius_m"]],
];
const DASHED = ["target_rpm_left", "target_rpm_right", "transfer_torque_nm"];

/** [dotted key, value] of a mapping with mappings in it ("blending.retarder_only_above_rpm"). */
function flat(mapping, prefix = "") {
  return Object.entries(mapping || {}).flatMap(([k, v]) =>
    v && typeof v === "object" && !Array.isArray(v)
      ? flat(v, `${prefix}${k}.`)
      : [[`${prefix}${k}`, v]],
  );
}

function pairs(mapping) {
  const entries = flat(mapping);
  if (!entries.length) return h("p", { class: "muted" }, "None.");
  return h(
    "table",
    { class: "pairs-table" },
    h(
      "tbody",
      null,
      entries.map(([k, v]) => h("tr", null, h("th", null, k), h("td", null, text(v)))),
    ),
  );
}

function planTable(plan) {
  const steps = plan.steps || [];
  const keys = [...new Set(steps.flatMap((s) => Object.keys(s)))];
  const rows = steps.map((s, k) => [k + 1, ...keys.map((key) => s[key])]);
  return table(
    "plan-steps",
    ["#", ...keys],
    rows.map((cells) => cells.map(text)),
  );
}

/** Each sensor's calibration when the run launched (issue 18), and an admin's override. */
function calibrationTable(settings) {
  const sensors = settings.calibration ?? {};
  if (!Object.keys(sensors).length) return h("p", { class: "muted" }, "None recorded (a dry run).");
  const keys = ["state", "certificate", "calibrated_at", "due_at", "by", "gain", "offset"];
  return h(
    "div",
    null,
    table(
      "calibration",
      ["sensor", ...keys],
      Object.entries(sensors).map(([name, s]) => [name, ...keys.map((k) => text(s[k]))]),
    ),
    settings.calibration_override
      ? h(
          "p",
          { class: "bad" },
          `Launched past an overdue sensor: ${settings.calibration_override}`,
        )
      : null,
  );
}

/** The bench's alarm records, with who acknowledged each (the alarm page acknowledges). */
function alarmsTable(alarms) {
  if (!alarms.length) return h("p", { class: "muted" }, "No alarm on the bench.");
  const keys = ["level", "channel", "value", "bound", "unit", "start_t_s", "end_t_s"];
  return table(
    "alarm-records",
    [...keys, "acknowledged"],
    alarms.map((a) => [
      ...keys.map((k) => text(a[k])),
      a.acked_at ? `${a.acked_by}: ${a.ack_comment}` : h("a", { href: "#/alarms" }, "not yet"),
    ]),
  );
}

function eventsTable(events) {
  if (!events.length) return h("p", { class: "muted" }, "No alarms or events.");
  const keys = ["t_s", "kind", "cause", "detail", "value"];
  const el = table(
    "events-table",
    keys,
    events.map((e) => keys.map((k) => text(e[k]))),
  );
  el.querySelectorAll("tbody tr").forEach((tr, k) => tr.classList.add(events[k].kind));
  return el;
}

function downloads(id) {
  const link = (path, label, query) =>
    h(
      "a",
      { class: "button secondary", href: apiUrl(`/runs/${id}${path}`, query).href, download: "" },
      label,
    );
  return h(
    "div",
    { class: "actions no-print" },
    link("/export.csv", "Download CSV"),
    link("/export.mf4", "Download MDF4"),
    link("/report.html", "Download the report (HTML)", { download: "true" }),
    h("button", { type: "button", class: "secondary", onclick: () => window.print() }, "Print"),
  );
}

async function drawPlots(container, id) {
  const channels = [...new Set(PLOTS.flatMap(([, , , c]) => c))];
  const [Plotly, data] = await Promise.all([
    loadPlotly(),
    api(`/runs/${id}/data`, { query: { points: POINTS, channels: channels.join(",") } }),
  ]);
  if (!data.t_s.length) {
    replace(container, h("p", { class: "muted" }, "No samples were recorded."));
    return;
  }
  const divs = PLOTS.map(([pid]) => h("div", { id: pid, class: "plot" }));
  replace(container, divs);
  const straight = data.channels.radius_m.every((r) => drawnRadius(r) === null);
  await Promise.all(
    PLOTS.map(([pid, title, unit, names]) =>
      Plotly.newPlot(
        pid,
        names.map((n) =>
          line(
            n,
            data.t_s,
            n === "radius_m" ? data.channels[n].map(drawnRadius) : data.channels[n],
            DASHED.includes(n) ? "dash" : "solid",
          ),
        ),
        layout(
          title,
          unit,
          pid === "report-radius" && straight
            ? {
                annotations: [
                  {
                    xref: "paper",
                    yref: "paper",
                    x: 0.5,
                    y: 0.5,
                    text: "straight throughout (R = ∞)",
                    showarrow: false,
                  },
                ],
              }
            : {},
        ),
        CONFIG,
      ),
    ),
  );
}

/** The paper's Figs. 26–28 as the server computes them for the report (analysis/report.py). */
async function drawPaperFigures(container, id) {
  const [Plotly, answer] = await Promise.all([loadPlotly(), api(`/runs/${id}/paper-figures`)]);
  const ids = Object.keys(answer.figures);
  if (!ids.length) {
    replace(container, h("p", { class: "muted" }, "No samples were recorded."));
    return;
  }
  replace(
    container,
    h("p", null, answer.note),
    ids.map((fid) => h("div", { id: fid, class: "plot" })),
  );
  await Promise.all(
    ids.map((fid) =>
      Plotly.newPlot(fid, answer.figures[fid].data, answer.figures[fid].layout, CONFIG),
    ),
  );
}

function launchButton(id) {
  return h(
    "button",
    {
      type: "button",
      class: "primary no-print",
      onclick: async (event) => {
        const out = event.target.nextElementSibling;
        try {
          await api(`/runs/${id}/launch`, { method: "POST" });
          go(`/live/${id}`);
        } catch (error) {
          out.textContent = error.message;
        }
      },
    },
    "Launch this run",
  );
}

export async function reportView(root, { params, me, constants }) {
  const id = Number(params.id);
  const run = await api(`/runs/${id}`);
  const heading = h("h1", null, `Run ${id}: ${run.plan_name} — ${run.status}`);
  if (run.status === "created" || run.status === "running") {
    replace(
      root,
      heading,
      run.status === "running"
        ? h(
            "p",
            null,
            "The run is under way: ",
            h("a", { href: `#/live/${id}` }, "watch it live"),
            ". Its report comes when it ends.",
          )
        : h("p", null, "The run is configured but not launched."),
      run.status === "created" && me.rights.includes("launch")
        ? [launchButton(id), h("p", { class: "form-message", role: "alert" })]
        : null,
      h("h2", null, "Plan"),
      planTable(run.plan),
    );
    return;
  }
  const report = await api(`/runs/${id}/report`);
  const plots = h("div", { class: "plots-report" }, h("p", { class: "muted" }, "Plots…"));
  const paperFigures = h("div", { class: "plots-report" }, h("p", { class: "muted" }, "Figures…"));
  const verdict = report.verdict;
  heading.append(
    " ",
    h(
      "span",
      {
        class: `verdict ${verdict === "pass" ? "pass" : verdict === "fail" ? "fail" : "reported"}`,
        dataset: { field: "verdict" },
      },
      verdict,
    ),
  );
  const info = {
    Kind: run.kind === "dry_run" ? "dry run (the twin in-process, unpaced)" : "bench",
    Bench: report.configuration.bench.name,
    Clock: run.kind === "dry_run" ? "lockstep (dry run)" : clockOf(run.settings),
    Status: run.status,
    Outcome: run.outcome_detail,
    Operator: run.operator,
    Created: dateTime(run.created_at),
    Started: dateTime(run.started_at),
    Ended: dateTime(run.ended_at),
    Samples: run.samples,
  };
  if (report.run.samples) {
    info["Raw data SHA-256"] = report.run.raw_sha256;
    info["Bench data SHA-256"] = report.run.bench_sha256;
  }
  const config = report.configuration;
  replace(
    root,
    heading,
    downloads(id),
    pairs(info),
    h("h2", { id: "results" }, "Vehicle equivalence (the verdict): Table 3, error per stop"),
    table3(report.results, constants),
    attributions(report.results),
    h("h2", { id: "basis" }, "What E rests on"),
    basisTable(report.results, constants.verdictChannels),
    h("h2", { id: "fidelity" }, "Load-simulation fidelity"),
    fidelityTable(report.results),
    h("h2", { id: "plots" }, "Plots"),
    plots,
    h("h2", { id: "paper-figures" }, "The paper's Figs. 26–28"),
    paperFigures,
    h("h2", { id: "configuration" }, "Configuration"),
    h("h3", null, `Plan ${run.plan_name}`),
    planTable(config.plan),
    h("h3", null, "Vehicle"),
    pairs({ name: config.vehicle.name, version: config.vehicle.version }),
    h("h4", null, "Parameters (overrides of the paper's Table 1)"),
    pairs(config.vehicle.parameters),
    h("h3", null, "Bench"),
    pairs(config.bench),
    h("h3", null, "Settings"),
    pairs(
      Object.fromEntries(
        Object.entries(config.settings).filter(([k]) => k !== "twin" && k !== "calibration"),
      ),
    ),
    h("h3", null, "The twin's truth"),
    truthOf(config.settings, pairs),
    h("h3", null, "Calibration"),
    calibrationTable(config.settings),
    h("h2", { id: "events" }, "Alarms and events"),
    h("h3", null, "Alarm records"),
    alarmsTable(report.alarms ?? []),
    eventsTable(report.events),
    h("h2", { id: "loop" }, "Loop and bus"),
    pairs(report.summary),
  );
  await Promise.all([drawPlots(plots, id), drawPaperFigures(paperFigures, id)]);
}
