// A plan version's diff (GET /plans/NAME/diff, worker/plan_diff.py) as the plans page writes it.

import { text } from "./format.js";

/** One step's edit as a sentence: its fields old → new, an added or removed step's values, or a
 * moved step's former place (numbered from 1, as the editor numbers steps). */
export function changeLine(c) {
  const n = c.change === "removed" ? c.old_index + 1 : c.new_index + 1;
  if (c.change === "moved") return `Step ${n} (${c.kind}) moved from step ${c.old_index + 1}`;
  const what =
    c.change === "changed"
      ? c.fields.map((f) => `${f.field} ${text(f.old)} → ${text(f.new)}`).join(", ")
      : c.fields.map((f) => `${f.field} ${text(c.change === "added" ? f.new : f.old)}`).join(", ");
  return `Step ${n} (${c.kind}) ${c.change}: ${what}`;
}
