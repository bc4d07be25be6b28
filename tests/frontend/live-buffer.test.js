// The live view's window (frontend/live-buffer.js): what it keeps, and its decimated view keeps
// every bucket's extremes in their order, as the server's analysis/decimate.py does.
import { test } from "node:test";
import assert from "node:assert/strict";

import { ChannelWindow, MAX_POINTS, STEP_S, WINDOW_S } from "../../frontend/live-buffer.js";

const range = (n, f) => Array.from({ length: n }, (_, k) => f(k));

test("keeps the last WINDOW_S + STEP_S seconds, and a missing channel reads null", () => {
  const w = new ChannelWindow(["a", "b"]);
  const t = range(5000, (k) => k * 0.01); // 50 s at 100 Hz
  w.push(t, { a: t.map((x) => 2 * x) });
  assert.equal(w.newest(), t.at(-1));
  assert.ok(w.t[0] >= w.newest() - WINDOW_S - STEP_S);
  assert.ok(w.t[0] - 0.01 < w.newest() - WINDOW_S - STEP_S);
  assert.equal(w.values.a.length, w.t.length);
  assert.deepEqual(
    w.values.a.slice(0, 3),
    w.t.slice(0, 3).map((x) => 2 * x),
  );
  assert.ok(w.values.b.every((v) => v === null));
});

test("the view holds at most its points and every extreme, in the order they came", () => {
  const w = new ChannelWindow(["x"]);
  const t = range(10_000, (k) => k * 0.001);
  const x = t.map((s) => Math.sin(40 * s));
  x[1234] = 9; // a one-sample spike
  x[8000] = -9;
  w.push(t, { x });
  const view = w.view(200);
  assert.equal(view.t.length, 200);
  assert.equal(Math.max(...view.series.x), 9);
  assert.equal(Math.min(...view.series.x), -9);
  assert.ok(view.series.x.indexOf(9) < view.series.x.indexOf(-9));
  for (let k = 1; k < view.t.length; k += 1) assert.ok(view.t[k] >= view.t[k - 1]);
});

test("a short window is drawn as it is, in new arrays (plotly redraws only new arrays)", () => {
  const w = new ChannelWindow(["x"]);
  w.push([0, 1, 2], { x: [5, null, 7] });
  const view = w.view();
  assert.deepEqual(view.t, [0, 1, 2]);
  assert.deepEqual(view.series.x, [5, null, 7]);
  assert.notEqual(view.t, w.t);
  assert.notEqual(view.series.x, w.values.x);
  assert.ok(MAX_POINTS >= 2);
});

test("a bucket of nulls stays null: no value is made up", () => {
  const w = new ChannelWindow(["x"]);
  const t = range(100, (k) => k * 0.1); // 10 s: all of it in the window
  w.push(t, { x: range(100, (k) => (k < 50 ? null : k)) });
  const view = w.view(10);
  assert.deepEqual(view.series.x.slice(0, 4), [null, null, null, null]);
  assert.equal(view.series.x.at(-1), 99);
});
