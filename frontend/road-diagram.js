// A small drawing of the vehicle on the mu-split road: from behind (lateral slope β, the left
// track on the low-adhesion side φ1, the right on φ2) and from the side (longitudinal slope α,
// uphill when α > 0). β > 0 lowers side 1, the left (docs/model.md).

import { s } from "./dom.js";

const LOW = "#9cc9e8"; // low adhesion (φ1), as ice
const HIGH = "#6b6b6b"; // high adhesion (φ2), as dry asphalt

function finite(value) {
  return Number.isFinite(value) ? value : 0;
}

function rearView(phi, beta) {
  const cx = 90;
  const cy = 78;
  return s(
    "g",
    null,
    s(
      "g",
      { transform: `rotate(${-beta} ${cx} ${cy})` },
      s("rect", { x: cx - 80, y: cy, width: 80, height: 14, fill: LOW }),
      s("rect", { x: cx, y: cy, width: 80, height: 14, fill: HIGH }),
      s("rect", { x: cx - 48, y: cy - 12, width: 22, height: 12, rx: 3, fill: "#222" }),
      s("rect", { x: cx + 26, y: cy - 12, width: 22, height: 12, rx: 3, fill: "#222" }),
      s("rect", {
        x: cx - 42,
        y: cy - 38,
        width: 84,
        height: 26,
        rx: 4,
        fill: "#c8a03c",
        stroke: "#6d5410",
      }),
    ),
    s("text", { x: 10, y: 112, class: "diagram-label" }, `φ1 = ${phi[0]}`),
    s("text", { x: 10, y: 124, class: "diagram-label" }, "left, low"),
    s("text", { x: 170, y: 112, "text-anchor": "end", class: "diagram-label" }, `φ2 = ${phi[1]}`),
    s("text", { x: 170, y: 124, "text-anchor": "end", class: "diagram-label" }, "right, high"),
    s(
      "text",
      { x: cx, y: 16, "text-anchor": "middle", class: "diagram-title" },
      `from behind: β = ${beta}°`,
    ),
  );
}

function sideView(alpha) {
  const cx = 90;
  const cy = 78;
  return s(
    "g",
    { transform: "translate(190 0)" },
    s(
      "g",
      { transform: `rotate(${-alpha} ${cx} ${cy})` },
      s("rect", { x: cx - 80, y: cy, width: 160, height: 7, fill: LOW }),
      s("rect", { x: cx - 80, y: cy + 7, width: 160, height: 7, fill: HIGH }),
      s("rect", { x: cx - 50, y: cy - 12, width: 100, height: 12, rx: 6, fill: "#222" }),
      s("rect", {
        x: cx - 44,
        y: cy - 36,
        width: 88,
        height: 24,
        rx: 4,
        fill: "#c8a03c",
        stroke: "#6d5410",
      }),
      s("path", {
        d: `M ${cx + 52} ${cy - 46} h 22 l -6 -5 m 6 5 l -6 5`,
        stroke: "#111",
        fill: "none",
        "stroke-width": 2,
      }),
    ),
    s(
      "text",
      { x: cx, y: 16, "text-anchor": "middle", class: "diagram-title" },
      `from the side: α = ${alpha}°${alpha > 0 ? " uphill" : alpha < 0 ? " downhill" : ""}`,
    ),
    s("text", { x: cx, y: 122, "text-anchor": "middle", class: "diagram-label" }, "driving →"),
  );
}

/** The diagram of a road {phi: [φ1, φ2], alpha_deg, beta_deg}. */
export function roadDiagram(road) {
  const phi = (road.phi || []).map((p) => (Number.isFinite(p) ? p : "?"));
  const alpha = finite(road.alpha_deg);
  const beta = finite(road.beta_deg);
  return s(
    "svg",
    {
      class: "road-diagram",
      viewBox: "0 0 380 130",
      role: "img",
      "aria-label": `The vehicle on the road: φ1 ${phi[0]} (left), φ2 ${phi[1]} (right), α ${alpha}°, β ${beta}°`,
    },
    rearView(phi, beta),
    sideView(alpha),
  );
}
