// A plan diff's changes as sentences (frontend/plan-diff.js).
import { test } from "node:test";
import assert from "node:assert/strict";

import { changeLine } from "../../frontend/plan-diff.js";

const field = (name, old, value) => ({ field: name, old, new: value });

test("a changed step names each field old → new", () => {
  const c = { change: "changed", old_index: 1, new_index: 1, kind: "brake" };
  const fields = [field("pressure_mpa", 2, 3), field("road.phi", [0.45, 0.8], [0.3, 0.8])];
  assert.equal(
    changeLine({ ...c, fields }),
    "Step 2 (brake) changed: pressure_mpa 2 → 3, road.phi [0.45,0.8] → [0.3,0.8]",
  );
});

test("an added step gives its values, a removed one its old place and values", () => {
  const added = { change: "added", old_index: null, new_index: 3, kind: "wait" };
  const removed = { change: "removed", old_index: 26, new_index: null, kind: "wait" };
  assert.equal(
    changeLine({ ...added, fields: [field("duration_s", null, 2)] }),
    "Step 4 (wait) added: duration_s 2",
  );
  assert.equal(
    changeLine({ ...removed, fields: [field("duration_s", 0.5, null)] }),
    "Step 27 (wait) removed: duration_s 0.5",
  );
});

test("a moved step says where it came from", () => {
  const moved = { change: "moved", old_index: 4, new_index: 10, kind: "brake", fields: [] };
  assert.equal(changeLine(moved), "Step 11 (brake) moved from step 5");
});
