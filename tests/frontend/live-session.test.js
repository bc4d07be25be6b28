// The live view's state and link policy (frontend/live-session.js), without a socket or a page.
import { test } from "node:test";
import assert from "node:assert/strict";

import { ChannelWindow } from "../../frontend/live-buffer.js";
import {
  RETRY_FIRST_MS,
  RETRY_MAX_MS,
  initialState,
  reduce,
  retryMs,
} from "../../frontend/live-session.js";

const windows = () => ({
  channels: new ChannelWindow(["speed_rpm_left"]),
  errors: new ChannelWindow(["speed", "torque_left"]),
});
const run = { status: "running", progress: null };
const alarm = { t_s: 1.5, kind: "alarm", cause: "overspeed", detail: "" };

test("reconnects soon, then ever less often, never beyond the cap", () => {
  assert.equal(retryMs(0), RETRY_FIRST_MS);
  assert.equal(retryMs(1), 2 * RETRY_FIRST_MS);
  assert.equal(retryMs(20), RETRY_MAX_MS);
  for (let k = 1; k < 10; k += 1) assert.ok(retryMs(k) >= retryMs(k - 1));
});

test("a window starts the plots afresh with its E history; frames add to them", () => {
  const w = windows();
  w.channels.push([0], { speed_rpm_left: [1] }); // before a reconnect
  let state = reduce(
    initialState(run),
    {
      type: "window",
      status: "running",
      t_s: [10, 11],
      channels: { speed_rpm_left: [1500, 1490] },
      e_history: { t_s: [10, 11], speed: [0.01, 0.02], torque_left: [null, 0.03] },
      events: [alarm],
    },
    w,
  );
  assert.deepEqual(w.channels.t, [10, 11]);
  assert.deepEqual(w.errors.values.torque_left, [null, 0.03]);
  assert.deepEqual(state.added, [alarm]);
  state = reduce(
    state,
    { type: "frame", t_s: [12], channels: { speed_rpm_left: [1480] }, e: { speed: 0.04 } },
    w,
  );
  assert.deepEqual(w.channels.values.speed_rpm_left, [1500, 1490, 1480]);
  assert.deepEqual(w.errors.values.speed, [0.01, 0.02, 0.04]);
  assert.deepEqual(w.errors.values.torque_left, [null, 0.03, null]);
  assert.deepEqual(state.added, []);
});

test("an event sent again (a reconnect's window) is listed once", () => {
  const w = windows();
  let state = reduce(initialState(run), { type: "frame", t_s: [1], events: [alarm] }, w);
  state = reduce(state, { type: "window", status: "running", t_s: [], events: [alarm] }, w);
  assert.equal(state.events.length, 1);
  assert.deepEqual(state.added, []);
});

test("the end carries the status and verdict; progress and wall time are kept", () => {
  const w = windows();
  const progress = { step: 2, steps: 3, elapsed_s: 4 };
  let state = reduce(initialState(run), { type: "frame", t_s: [1], progress, wall_s: 99 }, w);
  state = reduce(state, { type: "end", status: "completed", verdict: "pass" }, w);
  assert.equal(state.status, "completed");
  assert.equal(state.verdict, "pass");
  assert.deepEqual(state.progress, progress);
  assert.equal(state.wallS, 99);
  assert.equal(state.end.type, "end");
});
