// The dashboard's Constants from GET /constants (frontend/constants.js): one frozen object that
// the views receive in their context, and the paper's road classes.
import { test } from "node:test";
import assert from "node:assert/strict";

import { fromServer, roadKind } from "../../frontend/constants.js";

// the shape of GET /constants (api/routers/catalog.py constants), abridged
const BODY = {
  acceptance_limit: 0.05,
  table3: { horizontal: { left_torque: 0.0318 } },
  error_channels: ["left_torque", "speed", "a_new_channel"],
  verdict_channels: ["left_torque", "speed"],
  blending: { retarder_only_above_rpm: 800, mechanical_only_below_rpm: 300 },
  step_ranges: { speed_rpm: [0, 2000] },
  step_defaults: { wait: { kind: "wait", duration_s: 1 } },
  channels: { t_s: "s", speed_rpm_left: "rpm" },
};

test("the server's figures are taken as they are, with the dashboard's labels", () => {
  const c = fromServer(BODY);
  assert.equal(c.acceptanceLimit, 0.05);
  assert.deepEqual(c.table3, BODY.table3);
  assert.deepEqual(c.verdictChannels, ["left_torque", "speed"]);
  assert.deepEqual(c.stepRanges, { speed_rpm: [0, 2000] });
  assert.deepEqual(c.stepDefaults, BODY.step_defaults);
  assert.deepEqual(c.eChannels, [
    ["left_torque", "Left brake torque"],
    ["speed", "Speed"],
    ["a_new_channel", "a_new_channel"], // a channel the dashboard has no label for keeps its key
  ]);
});

test("the time axis is not a channel to pick or plot", () => {
  assert.deepEqual(fromServer(BODY).channels, { speed_rpm_left: "rpm" });
});

test("the constants cannot be changed after login", () => {
  const c = fromServer(BODY);
  assert.ok(Object.isFrozen(c));
  assert.throws(() => {
    c.acceptanceLimit = 1; // a module is strict: writing a frozen property throws
  }, TypeError);
});

test("the road class follows the slopes as physics/parameters.py road_kind does", () => {
  assert.equal(roadKind({ alpha_deg: 0, beta_deg: 0 }), "horizontal");
  assert.equal(roadKind({ alpha_deg: 10 }), "longitudinal");
  assert.equal(roadKind({ beta_deg: -5 }), "lateral");
  assert.equal(roadKind({ alpha_deg: 10, beta_deg: 10 }), "combined");
});
