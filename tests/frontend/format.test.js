// How the dashboard writes numbers, fractions, durations and clocks (frontend/format.js).
import { test } from "node:test";
import assert from "node:assert/strict";

import { clockOf, count, num, pct, seconds, text } from "../../frontend/format.js";

test("what is not known is a dash, never NaN or 'null'", () => {
  for (const value of [null, undefined, NaN, Infinity, "x"]) assert.equal(num(value), "—");
  assert.equal(pct(null), "—");
  assert.equal(seconds(undefined), "—");
  assert.equal(text(null), "—");
});

test("numbers, percentages and durations as an engineer reads them", () => {
  assert.equal(num(3.14159, 2), "3.14");
  assert.equal(pct(0.0123), "1.23 %");
  assert.equal(seconds(4.25), "4.3 s");
  assert.equal(seconds(42), "42 s");
  assert.equal(seconds(125), "2 min 5 s");
  assert.equal(text(0.1 + 0.2), "0.3");
  assert.equal(text({ a: 1 }), '{"a":1}');
});

test("a run's clock says whether the same seed gives the same numbers", () => {
  assert.equal(clockOf({}), "realtime (the bench's own clock)");
  assert.equal(clockOf({ clock: "lockstep" }), "lockstep, paced to real time, seed 0");
  assert.equal(
    clockOf({ clock: "lockstep", pace: "max", seed: 7 }),
    "lockstep, as fast as the link allows, seed 7",
  );
});

test("a count and its noun agree", () => {
  assert.equal(count(1, "stop"), "1 stop");
  assert.equal(count(0, "stop"), "0 stops");
  assert.equal(count(3, "step"), "3 steps");
});
