// What the live view plots (the service's LIVE_CHANNELS) and the error E, drawn as one plotly
// figure of five subplots. One figure, not five: each plotly update has a fixed cost, and one
// update of five subplots costs less than five. The figure only shows (no zoom, no hover:
// plotly then skips its interaction layers); the readouts above it give the current values.
//
// Plotly.react runs once (and again for a new road, whose Table 3 lines differ): every update
// after that changes the traces' data only, through Plotly.animate without redraw. That redraws
// the traces alone, at half the CPU of a react, which also redraws the ten axes with their tick
// labels, the titles and the E lines (measured in headless Chromium: ~45 against ~21 ms per
// update on a quiet machine; under load during a run ~100 against ~25 ms). For that the axis
// ranges are fixed, not plotly's autorange: a y range reaches from 0 past its subplot's data to
// a round number and changes only when the data leave it or shrink well inside it; the time
// axis steps by STEP_S. A changed range goes through Plotly.relayout of just that range (~25 ms).
// Five plots instead of one cost more (~54 against ~47 ms per react, ~26 against ~23 ms per
// data update), and scattergl draws in software here (--disable-gpu): about eight times slower.

import { STRAIGHT_ABOVE_M } from "./constants.js";
import { MAX_POINTS, STEP_S, WINDOW_S } from "./live-buffer.js";
import { CONFIG } from "./plots.js";

export const FIGURE = "live-plots";
const LIVE_CONFIG = { ...CONFIG, staticPlot: true };
const LEFT = "#1f77b4";
const RIGHT = "#e8710a";
const E_COLORS = {
  left_torque: LEFT,
  right_torque: RIGHT,
  speed: "#2ca02c",
  chamber_torque: "#9467bd",
};
const HEADROOM = 1.1; // a y range reaches 10 % past the data, then up to a round number:
const ROUND = [1, 1.5, 2, 3, 4, 5, 6, 8, 10]; // steps ≤ 1.5×: the data fill most of the height
const E_TOP_PCT = 6; // the E axis reaches at least this: the 5 % acceptance line stays in view
// data only, drawn at once: no transition, no frame delay, no full redraw
const DATA_ONLY = { transition: { duration: 0 }, frame: { duration: 0, redraw: false } };

/**
 * Subplots: title, unit, traces [channel, name, color, dash]; the last one is E.
 * @type {Array<[string, string, string[][]]>}
 */
const SUBPLOTS = [
  [
    "Brake torque: left, right",
    "N·m",
    [
      ["brake_torque_nm_left", "left brake torque", LEFT],
      ["brake_torque_nm_right", "right brake torque", RIGHT],
    ],
  ],
  [
    "Chamber torque against the model's transfer torque T_d (dashed)",
    "N·m",
    [
      ["chamber_torque_nm", "chamber torque", "#444"],
      ["transfer_torque_nm", "T_d (model)", "#d62728", "dash"],
    ],
  ],
  [
    "Spindle speed: left, right; the vehicle's target (dashed)",
    "rpm",
    [
      ["speed_rpm_left", "left speed", LEFT],
      ["speed_rpm_right", "right speed", RIGHT],
      ["target_rpm_left", "left target", LEFT, "dash"],
      ["target_rpm_right", "right target", RIGHT, "dash"],
    ],
  ],
  ["Turning radius R (straight: not drawn)", "m", [["radius_m", "R", "#444"]]],
];
export const CHANNEL_NAMES = SUBPLOTS.flatMap(([, , traces]) => traces.map(([channel]) => channel));
const E_AXIS = SUBPLOTS.length + 1;

/** R as drawn: no value while straight (null, or a radius too large to be a turn). */
export function drawnRadius(r) {
  return r === null || r === undefined || Math.abs(r) > STRAIGHT_ABOVE_M ? null : r;
}

const axis = (k) => (k === 1 ? "" : String(k));

function title(k, text) {
  return {
    xref: `x${axis(k)} domain`,
    yref: `y${axis(k)} domain`,
    x: 0,
    y: 1.02,
    xanchor: "left",
    yanchor: "bottom",
    text,
    showarrow: false,
    font: { size: 12 },
  };
}

/** A horizontal line across the E subplot with its label (`side` 0 left, 1 right). */
function level(value, text, color, dash, side) {
  return [
    {
      type: "line",
      xref: `x${E_AXIS} domain`,
      yref: `y${E_AXIS}`,
      x0: 0,
      x1: 1,
      y0: value,
      y1: value,
      line: { color, dash, width: 1.2 },
    },
    {
      xref: `x${E_AXIS} domain`,
      yref: `y${E_AXIS}`,
      x: side,
      y: value,
      xanchor: side ? "right" : "left",
      yanchor: "bottom",
      text,
      showarrow: false,
      font: { size: 10, color },
    },
  ];
}

/** The smallest round number (ROUND × 10^k) at or above v > 0. */
function roundUp(v) {
  const decade = 10 ** Math.floor(Math.log10(v));
  return ROUND.map((m) => m * decade).find((r) => r >= v * (1 - 1e-9));
}

const bound = (v) => (v > 0 ? roundUp(HEADROOM * v) : v < 0 ? -roundUp(-HEADROOM * v) : 0);

/** The y range for values (nulls skipped) from 0 out to round bounds; `previous` while it
 * still fits: the data inside it and needing more than half of it (no flapping to and fro). */
function yRange(values, previous, top = 1) {
  let low = 0;
  let high = 0;
  for (const v of values) {
    if (v === null) continue;
    if (v < low) low = v;
    if (v > high) high = v;
  }
  const wanted = [bound(low), low === 0 && high === 0 ? top : Math.max(top, bound(high))];
  const fits =
    previous &&
    previous[0] <= wanted[0] &&
    wanted[1] <= previous[1] &&
    2 * (wanted[1] - wanted[0]) > previous[1] - previous[0];
  return fits ? previous : wanted;
}

/** The time axis: the window, its end stepped by STEP_S once the run is past it. */
function timeRange(newest) {
  const end = Math.max(WINDOW_S + STEP_S, STEP_S * Math.ceil(newest / STEP_S));
  return [end - WINDOW_S - STEP_S, end];
}

/** The layout edits from ranges `before` to `after`: only the axes whose range changed (a
 * relayout of a few ranges redraws just those axes, at a fraction of a full react). */
function rangeChanges(before, after) {
  const edits = {};
  const same = (a, b) => a[0] === b[0] && a[1] === b[1];
  after.y.forEach((range, k) => {
    if (!same(before.x, after.x)) edits[`xaxis${axis(k + 1)}.range`] = after.x;
    if (!same(before.y[k], range)) edits[`yaxis${axis(k + 1)}.range`] = range;
  });
  return edits;
}

function channelTraces(view) {
  return SUBPLOTS.flatMap(([, , specs], k) =>
    specs.map(([channel, name, color, dash]) => ({
      type: "scatter",
      mode: "lines",
      name,
      x: view.t,
      y: channel === "radius_m" ? view.series[channel].map(drawnRadius) : view.series[channel],
      xaxis: `x${axis(k + 1)}`,
      yaxis: `y${axis(k + 1)}`,
      line: { color, dash: dash || "solid", width: 1.5 },
    })),
  );
}

function errorTraces(eView, eChannels) {
  return eChannels.map(([key, label]) => ({
    type: "scatter",
    mode: "lines",
    name: `E ${label.toLowerCase()}`,
    x: eView.t,
    y: eView.series[key].map((e) => (e === null ? null : 100 * e)),
    xaxis: `x${E_AXIS}`,
    yaxis: `y${E_AXIS}`,
    line: { color: E_COLORS[key], width: 1.5, shape: "hv" },
  }));
}

/**
 * The figure's layout for the current stop's road and the axis ranges ({x, y: [per subplot]}),
 * with the acceptance limit and the paper's Table 3 figures for that road as levels.
 * @param {import("./constants.js").Constants} constants
 */
function figureLayout(road, ranges, constants) {
  const { acceptanceLimit, table3 } = constants;
  const levels = [
    level(100 * acceptanceLimit, `acceptance limit ${100 * acceptanceLimit} %`, "#c00", "dash", 1),
  ];
  Object.entries(table3[road] || {}).forEach(([key, paper], k) => {
    levels.push(
      level(
        100 * paper,
        `paper ${key.replace("_", " ")} ${(100 * paper).toFixed(1)} %`,
        E_COLORS[key],
        "dot",
        k % 2,
      ),
    );
  });
  const eTitle = `Error E of the current stop, running E_max: left, right torque, speed, chamber${road ? `; paper's Table 3: ${road}` : ""}`;
  const layout = {
    grid: { rows: 3, columns: 2, pattern: "independent", xgap: 0.1, ygap: 0.32 },
    margin: { l: 60, r: 16, t: 28, b: 36 },
    showlegend: false,
    shapes: levels.map(([shape]) => shape),
    annotations: [
      ...SUBPLOTS.map(([text], k) => title(k + 1, text)),
      title(E_AXIS, eTitle),
      ...levels.map(([, note]) => note),
    ],
  };
  SUBPLOTS.forEach(([, unit], k) => {
    layout[`xaxis${axis(k + 1)}`] = { type: "linear", range: ranges.x, title: { text: "t / s" } };
    layout[`yaxis${axis(k + 1)}`] = { type: "linear", range: ranges.y[k], title: { text: unit } };
  });
  layout[`xaxis${E_AXIS}`] = {
    type: "linear",
    range: ranges.x,
    title: { text: "t / s" },
    domain: [0, 1],
  }; // the whole last row
  layout[`yaxis${E_AXIS}`] = {
    type: "linear",
    range: ranges.y[E_AXIS - 1],
    title: { text: "E / %" },
  };
  return layout;
}

/** The live figure, drawn from the windows of the channels and of E. */
export class LivePlots {
  /** @param {import("./constants.js").Constants} constants */
  constructor(Plotly, channels, errors, constants) {
    this.Plotly = Plotly;
    this.constants = constants;
    /** @type {import("./live-buffer.js").ChannelWindow} */
    this.channels = channels;
    /** @type {import("./live-buffer.js").ChannelWindow} */
    this.errors = errors;
    this.shown = null;
    // one point per pixel column of a subplot is all it can show (min/max kept): ≤ MAX_POINTS
    const width = document.getElementById(FIGURE).clientWidth / 2;
    this.points = Math.min(MAX_POINTS, Math.max(200, 2 * Math.round(width / 2)));
  }

  /** The axis ranges for these traces: the ones drawn while they still fit. */
  ranges(traces) {
    const previous = this.shown ? this.shown.ranges.y : [];
    const y = Array.from({ length: E_AXIS }, (_, k) => {
      const values = traces.filter((tr) => tr.yaxis === `y${axis(k + 1)}`).flatMap((tr) => tr.y);
      return yRange(values, previous[k], k === E_AXIS - 1 ? E_TOP_PCT : 1);
    });
    return { x: timeRange(this.channels.newest()), y };
  }

  /** Draw for the current stop's road; resolves when plotly is done. */
  async draw(road) {
    const traces = [
      ...channelTraces(this.channels.view(this.points)),
      ...errorTraces(this.errors.view(), this.constants.eChannels),
    ];
    const ranges = this.ranges(traces);
    if (!this.shown || this.shown.road !== road) {
      // the config once: given again, plotly compares it with the plot's on every redraw
      const config = this.shown ? undefined : LIVE_CONFIG;
      this.shown = { road, ranges };
      return this.Plotly.react(FIGURE, traces, figureLayout(road, ranges, this.constants), config);
    }
    const moved = rangeChanges(this.shown.ranges, ranges);
    this.shown.ranges = ranges;
    if (Object.keys(moved).length) await this.Plotly.relayout(FIGURE, moved);
    const data = traces.map(({ x, y }) => ({ x, y }));
    return this.Plotly.animate(FIGURE, { data, traces: [...traces.keys()] }, DATA_ONLY);
  }
}
