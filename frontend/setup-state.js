// The setup form's state and the POST /runs body it stands for, apart from the form's elements
// (setup.js binds its fields to this state): pure functions, tested in node.

import { roadBody } from "./road-fields.js";

export const WAIT_S = 0.5; // the pause after each custom stop, as in the paper plan

/** A custom stop's plan steps, in order: its spin-up, its brake on its road, a pause. */
export function stopSteps(stop) {
  return [
    { kind: "spin_up", speed_rpm: stop.speed },
    {
      kind: "brake",
      pressure_mpa: stop.pressure,
      until_rpm: stop.until,
      road: roadBody(stop),
    },
    { kind: "wait", duration_s: WAIT_S },
  ];
}

/**
 * Where stop `index`'s spin-up and brake sit in the body's plan, as the server's 422 names
 * them ("plan.steps[4]"): counted from the same `stopSteps` that builds the plan.
 * @param {object[]} stops
 * @param {number} index
 */
export function stopLocs(stops, index) {
  const first = stops.slice(0, index).reduce((n, stop) => n + stopSteps(stop).length, 0);
  const steps = stopSteps(stops[index]);
  const at = (kind) => `plan.steps[${first + steps.findIndex((s) => s.kind === kind)}]`;
  return { spin: at("spin_up"), brake: at("brake") };
}

/** A new custom stop: 1500 rpm to rest at 1 MPa on the horizontal road of Table 2. */
export function newStop(presets) {
  const road = presets.horizontal;
  return {
    preset: "horizontal",
    phi1: road.phi[0],
    phi2: road.phi[1],
    alpha: road.alpha_deg,
    beta: road.beta_deg,
    speed: 1500,
    pressure: 1,
    until: 0,
  };
}

/** The clock settings a bench offers first: lockstep on the twin, realtime on hardware. */
export function clockOf(bench) {
  const clocks = (bench && bench.clocks) || ["realtime"];
  return { clock: clocks[0], pace: "realtime", seed: 0, twin_truth: "default", twin_set: "" };
}

/**
 * A fresh form's state: the paper plan's first stop on the first bench, the newest vehicle;
 * or, given `saved` (a stored plan's name, the plan editor's Launch link), that plan.
 * @param {{benches: object[], vehicles: object[], presets: object, blending: object, saved?: string | null}} catalog
 */
export function initialState({ benches, vehicles, presets, blending, saved = null }) {
  const newest = vehicles.reduce((a, b) => (b.id > a.id ? b : a), vehicles[0] || {});
  return {
    source: saved ? "saved" : "paper",
    savedPlan: saved,
    paperStops: [1],
    planName: "custom",
    stops: [newStop(presets)],
    bench_id: benches[0] ? benches[0].id : null,
    vehicle_id: newest.id ?? null,
    variant: "d",
    period_s: 0.001,
    blending: { ...blending },
    ...clockOf(benches[0]),
  };
}

/** "NAME=VALUE, …" as {NAME: VALUE}; a value that is no number goes as null (the server then
 * names the field). */
export function parseTwinSet(text) {
  const entries = text.split(/[\s,]+/).filter(Boolean);
  return Object.fromEntries(
    entries.map((entry) => {
      const [name, value] = entry.split("=");
      const number = value === undefined || value.trim() === "" ? NaN : Number(value);
      return [name, Number.isFinite(number) ? number : null];
    }),
  );
}

/** The POST /runs body (without dry_run) the state stands for. */
export function runBody(state) {
  const common = {
    bench_id: state.bench_id,
    vehicle_id: state.vehicle_id,
    variant: state.variant,
    period_s: state.period_s,
    blending: { ...state.blending },
    clock: state.clock,
    pace: state.pace,
    seed: state.seed,
    // the twin's truth is a lockstep run's (a hardware bench keeps its own)
    ...(state.clock === "lockstep"
      ? { twin_truth: state.twin_truth, twin_set: parseTwinSet(state.twin_set) }
      : {}),
  };
  if (state.source === "saved") return { plan: state.savedPlan, ...common }; // its newest version
  if (state.source === "paper") {
    return { plan: "paper", stops: [...state.paperStops].sort((a, b) => a - b), ...common };
  }
  const steps = state.stops.flatMap(stopSteps);
  return { plan: { name: state.planName, steps }, ...common };
}
