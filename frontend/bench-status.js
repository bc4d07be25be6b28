// The bench status cards: link, state, heartbeat age, current run, faults and alarms.

import { linkProblem, subscribe } from "./benches.js";
import { h, replace } from "./dom.js";
import { estopBench } from "./estop.js";
import { num } from "./format.js";

/** The sensors not in date, by state ("overdue: speed_right; calibrate soon: pressure_left"),
 * or that all are; sensors with no record are counted, never blocking. */
function calibrationText(sensors) {
  const by = {};
  for (const [name, entry] of Object.entries(sensors ?? {})) (by[entry.state] ??= []).push(name);
  const parts = ["overdue", "calibrate soon"]
    .filter((state) => by[state])
    .map((state) => `${state}: ${by[state].join(", ")}`);
  const none = by["not calibrated"]?.length ?? 0;
  if (none) parts.push(`${none} not calibrated`);
  return parts.length ? parts.join("; ") : "every sensor in date";
}

function card(bench) {
  const st = bench.status;
  const lost = linkProblem(bench);
  const run = st.current_run_id;
  return h(
    "section",
    { class: `card bench ${lost ? "lost" : "ok"}`, dataset: { benchId: bench.id } },
    h(
      "div",
      { class: "bench-head" },
      h("h2", null, `Bench ${bench.name}`),
      h(
        "button",
        {
          type: "button",
          class: "estop-bench",
          onclick: () => estopBench(bench),
          "aria-label": `E-stop ${bench.name}`,
        },
        "E-STOP this bench",
      ),
    ),
    h(
      "dl",
      { class: "pairs" },
      h("dt", null, "Link"),
      h(
        "dd",
        { class: st.connected ? "good" : "bad", dataset: { field: "connected" } },
        st.connected ? "connected" : "not connected",
      ),
      h("dt", null, "State"),
      h("dd", { dataset: { field: "state" } }, st.state),
      h("dt", null, "Heartbeat"),
      h(
        "dd",
        { class: lost ? "bad" : "", dataset: { field: "heartbeat" } },
        st.heartbeat_age_s === null ? "never seen" : `${num(st.heartbeat_age_s, 2)} s ago`,
      ),
      h("dt", null, "Current run"),
      h(
        "dd",
        { dataset: { field: "run" } },
        run ? h("a", { href: `#/live/${run}` }, `run ${run} (watch live)`) : "none",
      ),
      h("dt", null, "Faults"),
      h(
        "dd",
        { class: st.faults.length ? "bad" : "" },
        st.faults.length ? st.faults.join(", ") : "none",
      ),
      h("dt", null, "Calibration"),
      h(
        "dd",
        {
          class: Object.values(bench.calibration ?? {}).some((c) => c.state === "overdue")
            ? "bad"
            : "",
          dataset: { field: "calibration" },
        },
        calibrationText(bench.calibration),
        " ",
        h("a", { href: `#/benches/${bench.id}/calibration` }, "records"),
      ),
      h("dt", null, "Axle, bus"),
      h("dd", null, `${bench.axle}; ${bench.bus}`),
    ),
    st.detail ? h("p", { class: "bad" }, st.detail) : null,
    h("h3", null, "Alarms of the current run"),
    st.alarms.length
      ? h(
          "ul",
          { class: "alarms" },
          st.alarms.map((a) => h("li", null, `${num(a.t_s, 2)} s ${a.cause}: ${a.detail}`)),
        )
      : h("p", { class: "muted" }, "none"),
  );
}

/** [element, stop]: the cards, updated on every poll; marks the first render for benchmarks. */
export function benchStatus() {
  const el = h(
    "div",
    { class: "bench-status", "aria-live": "off" },
    h("p", { class: "muted" }, "Bench status…"),
  );
  let first = true;
  const stop = subscribe((benches) => {
    replace(el, benches.length ? benches.map(card) : h("p", null, "No bench is configured."));
    if (first) {
      first = false;
      el.dataset.ready = "true";
      performance.mark("trackbench:bench-status");
    }
  });
  return [el, stop];
}
