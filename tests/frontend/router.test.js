// Hash routes (frontend/router.js): patterns with parameters, decoded, and nothing else matched.
import { test } from "node:test";
import assert from "node:assert/strict";

import { match, route } from "../../frontend/router.js";

test("a pattern's parameters come back decoded; an unknown path matches nothing", () => {
  const live = () => "live";
  const runs = () => "runs";
  route("/live/:id", live);
  route("/runs", runs);
  assert.deepEqual(match("/live/7"), { view: live, params: { id: "7" } });
  assert.deepEqual(match("/live/a%20b").params, { id: "a b" });
  assert.equal(match("/runs").view, runs);
  assert.equal(match("/live/7/extra"), null);
  assert.equal(match("/nowhere"), null);
});
