// The setup form's state and its POST /runs body (frontend/setup-state.js), without a page.
import { test } from "node:test";
import assert from "node:assert/strict";

import {
  WAIT_S,
  initialState,
  newStop,
  parseTwinSet,
  runBody,
  stopLocs,
  stopSteps,
} from "../../frontend/setup-state.js";

const presets = { horizontal: { phi: [0.3, 0.7], alpha_deg: 0, beta_deg: 0 } };
const twin = { id: 1, name: "twin", clocks: ["lockstep", "realtime"] };
const hardware = { id: 2, name: "rig", clocks: ["realtime"] };
const vehicles = [
  { id: 3, name: "v", version: 1 },
  { id: 7, name: "v", version: 2 },
];
const blending = { retarder_only_above_rpm: 600, mechanical_only_below_rpm: 300 };
const fresh = (benches = [twin]) => initialState({ benches, vehicles, presets, blending });

test("a fresh form is the paper's first stop, lockstep on the twin, the newest vehicle", () => {
  assert.deepEqual(runBody(fresh()), {
    plan: "paper",
    stops: [1],
    bench_id: 1,
    vehicle_id: 7,
    variant: "d",
    period_s: 0.001,
    blending,
    clock: "lockstep",
    pace: "realtime",
    seed: 0,
    twin_truth: "default",
    twin_set: {},
  });
});

test("a hardware bench's run carries no twin truth", () => {
  const body = runBody(fresh([hardware]));
  assert.equal(body.clock, "realtime");
  assert.equal("twin_truth" in body, false);
  assert.equal("twin_set" in body, false);
});

test("custom stops become their plan steps, and each field's 422 loc is its step's", () => {
  const state = fresh();
  state.source = "custom";
  state.stops.push({ ...newStop(presets), speed: 900, pressure: 2 });
  const body = runBody(state);
  assert.equal(body.plan.name, "custom");
  assert.deepEqual(
    body.plan.steps.map((s) => s.kind),
    ["spin_up", "brake", "wait", "spin_up", "brake", "wait"],
  );
  assert.equal(body.plan.steps[3].speed_rpm, 900);
  assert.equal(body.plan.steps[5].duration_s, WAIT_S);
  const { spin, brake } = stopLocs(state.stops, 1);
  assert.equal(spin, "plan.steps[3]");
  assert.equal(brake, "plan.steps[4]");
  const steps = stopSteps(state.stops[1]);
  assert.deepEqual(body.plan.steps.slice(3, 6), steps);
});

test("paper stops go in plan order; twin deviations as numbers, a bad one as null", () => {
  const state = fresh();
  state.paperStops = [6, 2, 4];
  state.twin_set = "brake_mu_scale=1.1, retarder_lag_s=x  torque_meter_delay_s=";
  const body = runBody(state);
  assert.deepEqual(body.stops, [2, 4, 6]);
  assert.deepEqual(body.twin_set, {
    brake_mu_scale: 1.1,
    retarder_lag_s: null,
    torque_meter_delay_s: null,
  });
  assert.deepEqual(parseTwinSet(""), {});
});

test("a saved plan, chosen by its name, runs as stored (its newest version)", () => {
  const state = initialState({ benches: [twin], vehicles, presets, blending, saved: "mine" });
  const body = runBody(state);
  assert.equal(body.plan, "mine");
  assert.equal("stops" in body, false);
  assert.equal(body.bench_id, 1);
});
