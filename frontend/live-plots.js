// What the live view plots (the service's LIVE_CHANNELS) and the error E, drawn as one plotly
// figure of five subplots with Plotly.react. One figure, not five: each plotly redraw has a
// fixed cost, and one redraw of five subplots costs less than three separate plots. The figure
// only shows (no zoom, no hover: plotly then skips its interaction layers on every redraw); the
// readouts above it give the current values.

import { ACCEPTANCE_LIMIT, E_CHANNELS, STRAIGHT_ABOVE_M, TABLE3 } from "./constants.js";
import { MAX_POINTS, WINDOW_S } from "./live-buffer.js";
import { CONFIG } from "./plots.js";

export const FIGURE = "live-plots";
const LIVE_CONFIG = { ...CONFIG, staticPlot: true };
const LEFT = "#1f77b4";
const RIGHT = "#e8710a";
const E_COLORS = { left_torque: LEFT, right_torque: RIGHT, speed: "#2ca02c", chamber_torque: "#9467bd" };

/** Subplots: title, unit, traces [channel, name, color, dash]; the last one is E. */
const SUBPLOTS = [
  ["Brake torque: left, right", "N·m", [
    ["brake_torque_nm_left", "left brake torque", LEFT], ["brake_torque_nm_right", "right brake torque", RIGHT]]],
  ["Chamber torque against the model's transfer torque T_d (dashed)", "N·m", [
    ["chamber_torque_nm", "chamber torque", "#444"], ["transfer_torque_nm", "T_d (model)", "#d62728", "dash"]]],
  ["Spindle speed: left, right; the vehicle's target (dashed)", "rpm", [
    ["speed_rpm_left", "left speed", LEFT], ["speed_rpm_right", "right speed", RIGHT],
    ["target_rpm_left", "left target", LEFT, "dash"], ["target_rpm_right", "right target", RIGHT, "dash"]]],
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
  return { xref: `x${axis(k)} domain`, yref: `y${axis(k)} domain`, x: 0, y: 1.02, xanchor: "left", yanchor: "bottom",
    text, showarrow: false, font: { size: 12 } };
}

/** A horizontal line across the E subplot with its label (`side` 0 left, 1 right). */
function level(value, text, color, dash, side) {
  return [
    { type: "line", xref: `x${E_AXIS} domain`, yref: `y${E_AXIS}`, x0: 0, x1: 1, y0: value, y1: value, line: { color, dash, width: 1.2 } },
    { xref: `x${E_AXIS} domain`, yref: `y${E_AXIS}`, x: side, y: value, xanchor: side ? "right" : "left", yanchor: "bottom",
      text, showarrow: false, font: { size: 10, color } },
  ];
}

function errorTraces(eView) {
  return E_CHANNELS.map(([key, label]) => ({
    type: "scatter", mode: "lines", name: `E ${label.toLowerCase()}`, x: eView.t,
    y: eView.series[key].map((e) => (e === null ? null : 100 * e)),
    xaxis: `x${E_AXIS}`, yaxis: `y${E_AXIS}`, line: { color: E_COLORS[key], width: 1.5, shape: "hv" },
  }));
}

/** The figure of the channels' and E's windows, for the current stop's road. */
function figure(view, eView, road, newest) {
  const range = [Math.max(0, newest - WINDOW_S), Math.max(WINDOW_S, newest)];
  const traces = SUBPLOTS.flatMap(([, , specs], k) => specs.map(([channel, name, color, dash]) => ({
    type: "scatter", mode: "lines", name, x: view.t,
    y: channel === "radius_m" ? view.series[channel].map(drawnRadius) : view.series[channel],
    xaxis: `x${axis(k + 1)}`, yaxis: `y${axis(k + 1)}`, line: { color, dash: dash || "solid", width: 1.5 },
  })));
  const eTraces = errorTraces(eView);
  const levels = [level(100 * ACCEPTANCE_LIMIT, `acceptance limit ${100 * ACCEPTANCE_LIMIT} %`, "#c00", "dash", 1)];
  Object.entries(TABLE3[road] || {}).forEach(([key, paper], k) => {
    levels.push(level(100 * paper, `paper ${key.replace("_", " ")} ${(100 * paper).toFixed(1)} %`, E_COLORS[key], "dot", k % 2));
  });
  const highest = Math.max(0, ...eTraces.flatMap((tr) => tr.y.filter((v) => v !== null)));
  const eTitle = `Error E of the current stop, running E_max: left, right torque, speed, chamber${road ? `; paper's Table 3: ${road}` : ""}`;
  const layout = {
    grid: { rows: 3, columns: 2, pattern: "independent", xgap: 0.1, ygap: 0.32 },
    margin: { l: 60, r: 16, t: 28, b: 36 },
    showlegend: false,
    shapes: levels.map(([shape]) => shape),
    annotations: [...SUBPLOTS.map(([text], k) => title(k + 1, text)), title(E_AXIS, eTitle), ...levels.map(([, note]) => note)],
  };
  SUBPLOTS.forEach(([, unit], k) => {
    layout[`xaxis${axis(k + 1)}`] = { type: "linear", range, title: { text: "t / s" } };
    layout[`yaxis${axis(k + 1)}`] = { type: "linear", title: { text: unit } };
  });
  layout[`xaxis${E_AXIS}`] = { type: "linear", range, title: { text: "t / s" }, domain: [0, 1] }; // the whole last row
  layout[`yaxis${E_AXIS}`] = { type: "linear", range: [0, Math.max(6, 1.1 * highest)], title: { text: "E / %" } };
  return [[...traces, ...eTraces], layout];
}

/** The live figure, drawn from the windows of the channels and of E. */
export class LivePlots {
  constructor(Plotly, channels, errors) {
    Object.assign(this, { Plotly, channels, errors, drawn: false });
    // one point per pixel column of a subplot is all it can show (min/max kept): ≤ MAX_POINTS
    const width = document.getElementById(FIGURE).clientWidth / 2;
    this.points = Math.min(MAX_POINTS, Math.max(200, 2 * Math.round(width / 2)));
  }

  /** Draw for the current stop's road; resolves when plotly is done. */
  draw(road) {
    const [traces, layout] = figure(this.channels.view(this.points), this.errors.view(), road, this.channels.newest());
    // the config once: given again, plotly compares it with the plot's on every redraw
    const config = this.drawn ? undefined : LIVE_CONFIG;
    this.drawn = true;
    return this.Plotly.react(FIGURE, traces, layout, config);
  }
}
