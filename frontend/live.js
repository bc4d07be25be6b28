// #/live/ID: a run as it happens. The link and the state are live-session.js's (the socket with
// its back-off; `reduce` from messages to state); this module draws them, once per animation
// frame at most. After each drawing the event "trackbench:live-render" tells how far the plots
// are ({t_s, receivedAt, wallS}: the newest sample drawn, performance.now() when it arrived,
// and the frame's wall_s: the UNIX time the worker handed that sample on).

import { api, sessionEnded } from "./api.js";
import { problem } from "./banner.js";
import { roadKind } from "./constants.js";
import { h, replace } from "./dom.js";
import { watchRun } from "./estop.js";
import { num, pct, seconds } from "./format.js";
import { ChannelWindow } from "./live-buffer.js";
import { CHANNEL_NAMES, FIGURE, LivePlots, drawnRadius } from "./live-plots.js";
import { loadPlotly } from "./plots.js";
import { LiveSession, initialState, reduce } from "./live-session.js";
import { holdControls } from "./run-hold.js";
import { table3 } from "./table3.js";

function socketUrl(id) {
  return `${location.protocol === "https:" ? "wss" : "ws"}://${location.host}/api/v1/runs/${id}/live`;
}

/** The road of the current stop (or the next one) for the paper's Table 3 lines. */
function stopRoad(plan, progress) {
  const steps = plan.steps || [];
  const from = progress && progress.step ? progress.step - 1 : 0;
  const brake =
    steps.slice(from).find((s) => s.kind === "brake") || steps.find((s) => s.kind === "brake");
  return brake ? roadKind(brake.road) : null;
}

export async function liveView(root, { params, onLeave, alive, constants }) {
  const { eChannels } = constants;
  const id = Number(params.id);
  watchRun(id);
  onLeave(() => {
    watchRun(null);
    problem("live", null);
  });
  const run = await api(`/runs/${id}`);
  const channels = new ChannelWindow(CHANNEL_NAMES);
  const errors = new ChannelWindow(eChannels.map(([key]) => key));
  const windows = { channels, errors };
  let state = initialState(run);
  let receivedAt = 0;
  let dirty = false;
  let drawing = false;

  const status = h("span", { class: "status", dataset: { status: run.status } }, run.status);
  const progressBar = h("progress", { max: 1, value: 0 });
  const progressText = h("span", { class: "progress-text" });
  const radius = h("span", { class: "readout", dataset: { field: "radius" } }, "R —");
  const eNow = h("span", { class: "readout", dataset: { field: "e" } });
  const noAlarm = h("li", { class: "muted" }, "none");
  const alarmList = h("ul", { class: "alarms", dataset: { field: "alarms" } }, noAlarm);
  const eventList = h("ol", { class: "events", dataset: { field: "events" } });
  const endPanel = h("section", { class: "card run-end", hidden: true });
  const plots = h("div", { id: FIGURE, class: "live-plot" });
  const holding = run.kind === "dry_run" ? null : holdControls(id);
  replace(
    root,
    h(
      "h1",
      null,
      `Run ${id}: ${run.plan_name} `,
      status,
      run.kind === "dry_run" ? h("span", { class: "muted" }, " (dry run)") : null,
    ),
    h("div", { class: "progress" }, progressBar, progressText),
    holding ? holding.element : null,
    h("div", { class: "readouts" }, radius, eNow),
    endPanel,
    h(
      "div",
      { class: "live" },
      plots,
      h(
        "aside",
        { class: "live-side" },
        h("section", { class: "card" }, h("h2", null, "Alarms"), alarmList),
        h("section", { class: "card" }, h("h2", null, "Events"), eventList),
      ),
    ),
  );
  showStatus();
  const livePlots = new LivePlots(await loadPlotly(), channels, errors, constants);

  function addEvents(list) {
    for (const e of list) {
      const item = h(
        "li",
        { class: `event ${e.kind}`, dataset: { kind: e.kind, cause: e.cause } },
        `${num(e.t_s, 2)} s ${e.kind} ${e.cause}: ${e.detail}`,
      );
      eventList.prepend(item);
      if (e.kind === "alarm") {
        noAlarm.remove();
        alarmList.prepend(item.cloneNode(true));
      }
    }
  }

  function showStatus() {
    status.textContent = state.verdict ? `${state.status}, ${state.verdict}` : state.status;
    status.dataset.status = state.status;
    if (holding) holding.update(state.status, state.progress);
  }

  function take(message) {
    state = reduce(state, message, windows);
    if (message.type === "window") problem("live", null);
    showStatus();
    if (message.type === "end") return finish(message);
    addEvents(state.added);
    receivedAt = performance.now();
    dirty = true;
    requestAnimationFrame(draw);
  }

  function drawText() {
    const progress = state.progress;
    if (progress && progress.steps) {
      progressBar.max = progress.steps;
      progressBar.value = progress.step;
      progressText.textContent = `Step ${progress.step} of ${progress.steps}${progress.step_kind ? ` (${progress.step_kind})` : ""}${progress.held ? " · held" : ""} · ${num(progress.elapsed_s, 1)} s test time · ${progress.remaining_s === null ? "time left unknown" : `about ${seconds(progress.remaining_s)} left`}`;
    }
    const r = channels.t.length
      ? channels.values.radius_m[channels.values.radius_m.length - 1]
      : undefined;
    radius.textContent =
      r === undefined ? "R —" : drawnRadius(r) === null ? "R: straight" : `R: ${num(r, 0)} m`;
    const last = (key) => errors.values[key][errors.values[key].length - 1];
    eNow.textContent = `E now: ${eChannels.map(([key, label]) => `${label.toLowerCase()} ${pct(last(key) ?? null)}`).join(" · ")}`;
  }

  async function draw() {
    if (!dirty || drawing || !alive()) return;
    dirty = false;
    drawing = true;
    const newest = channels.newest();
    const arrived = receivedAt;
    const handedOn = state.wallS;
    try {
      drawText();
      await livePlots.draw(stopRoad(run.plan, state.progress));
      document.dispatchEvent(
        new CustomEvent("trackbench:live-render", {
          detail: { t_s: newest, receivedAt: arrived, wallS: handedOn },
        }),
      );
    } finally {
      drawing = false;
      if (dirty) requestAnimationFrame(draw);
    }
  }

  function finish(message) {
    const progress = state.progress;
    if (progress)
      progressText.textContent = `Ended after ${num(progress.elapsed_s, 1)} s of step ${progress.step} of ${progress.steps}`;
    endPanel.hidden = false;
    const link = h(
      "a",
      { href: `#/runs/${id}` },
      message.status === "created" ? "Its configuration" : "Open the report",
    );
    replace(
      endPanel,
      h(
        "h2",
        null,
        message.status === "created"
          ? `Run ${id} has not been launched`
          : `Run ${id} ended: ${message.status}`,
      ),
      message.results ? table3(message.results, constants) : null,
      h("p", null, link),
    );
  }

  const session = new LiveSession(socketUrl(id), {
    onMessage: take,
    onUnauthorized: sessionEnded,
    onGone: (reason) => {
      problem("live", null);
      replace(endPanel, h("p", { class: "bad" }, reason));
      endPanel.hidden = false;
    },
    onLost: (waitMs) =>
      problem(
        "live",
        `Live link lost for run ${id}: the connection dropped; reconnecting in ${seconds(waitMs / 1000)}…`,
      ),
    alive,
  });
  onLeave(() => session.close());
}
