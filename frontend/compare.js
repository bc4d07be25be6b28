// #/compare?ids=1,2: two or more runs overlaid, channel by channel, on each run's own time axis
// (GET /runs/compare), with each run's verdict and Table 3 side by side.

import { api } from "./api.js";
import { h, replace } from "./dom.js";
import { drawnRadius } from "./live-plots.js";
import { CONFIG, layout, line, loadPlotly } from "./plots.js";
import { go } from "./router.js";
import { table3 } from "./table3.js";

const POINTS = 1000;
const DEFAULT = ["speed_rpm_left", "brake_torque_nm_left", "brake_torque_nm_right"];

function picker(ids, chosen, channels) {
  const form = h(
    "form",
    { class: "channel-picker no-print", "aria-label": "Channels" },
    h(
      "fieldset",
      null,
      h("legend", null, "Channels"),
      Object.keys(channels).map((name) =>
        h(
          "label",
          { class: "choice" },
          h("input", {
            type: "checkbox",
            name: "channel",
            value: name,
            checked: chosen.includes(name),
          }),
          name,
        ),
      ),
    ),
    h("button", { type: "submit", class: "primary" }, "Show"),
  );
  form.addEventListener("submit", (event) => {
    event.preventDefault();
    const channels = [...form.querySelectorAll("[name=channel]:checked")].map((c) => c.value);
    go("/compare", { ids: ids.join(","), channels: channels.join(",") });
  });
  return form;
}

export async function compareView(root, { query, constants }) {
  const { channels } = constants;
  const ids = (query.get("ids") || "")
    .split(",")
    .map(Number)
    .filter((n) => Number.isInteger(n) && n > 0);
  const chosen = (query.get("channels") || DEFAULT.join(","))
    .split(",")
    .filter((c) => c in channels);
  if (ids.length < 2) {
    replace(
      root,
      h("h1", null, "Compare runs"),
      h("p", null, "Tick two or more runs in ", h("a", { href: "#/runs" }, "the run list"), "."),
    );
    return;
  }
  replace(
    root,
    h("h1", null, `Compare runs ${ids.join(", ")}`),
    h("p", { class: "muted" }, "Loading…"),
  );
  const [Plotly, answer] = await Promise.all([
    loadPlotly(),
    api("/runs/compare", { query: { ids, channels: chosen.join(","), points: POINTS } }),
  ]);
  const plots = chosen.map((name) => h("div", { class: "plot", id: `compare-${name}` }));
  replace(
    root,
    h("h1", null, `Compare runs ${ids.join(", ")}`),
    picker(ids, chosen, channels),
    h("div", { class: "compare-plots" }, plots),
    h(
      "div",
      { class: "compare-tables" },
      answer.runs.map(({ report }) =>
        h(
          "section",
          { class: "card" },
          h(
            "h2",
            null,
            h("a", { href: `#/runs/${report.run.run_id}` }, `Run ${report.run.run_id}`),
            `: ${report.run.plan_name} — ${report.run.status}, ${report.verdict}`,
          ),
          table3(report.results, constants),
        ),
      ),
    ),
  );
  await Promise.all(
    chosen.map((name, k) =>
      Plotly.newPlot(
        plots[k],
        answer.runs.map(({ report, data }) =>
          line(
            `run ${report.run.run_id}`,
            data.t_s,
            name === "radius_m" ? data.channels[name].map(drawnRadius) : data.channels[name],
          ),
        ),
        layout(name, channels[name], { xaxis: { title: { text: "t / s since the run began" } } }),
        CONFIG,
      ),
    ),
  );
}
