"""What changed between two versions of a plan, step by step: the steps added, removed and
changed (each changed field with its old and new value), so that a reviewer reads a new version
as a list of edits rather than two bodies side by side.

Steps are matched as difflib matches lines: the longest runs of identical steps stay, and what
lies between is an edit; there a step facing a step is "changed", a step left over is "added" or
"removed". An added step's fields go from None, a removed one's to None. A step removed in one
place and added, the same, in another is "moved" (no fields): the reviewer reads one edit, not
two. Bodies are compared as saved (plan_body: every key of a step's kind written out).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from difflib import SequenceMatcher
from typing import Any, Literal

Change = Literal["added", "removed", "changed", "moved"]


@dataclass(frozen=True)
class FieldChange:
    field: str  # dotted within the step: "pressure_mpa", "road.phi"
    old: Any
    new: Any


@dataclass(frozen=True)
class StepChange:
    change: Change
    old_index: int | None  # the step's index in the old version (None: added)
    new_index: int | None  # in the new version (None: removed)
    kind: str  # the new step's kind (the old one's when removed)
    fields: list[FieldChange]


def _flat(step: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    """A step's values by dotted key: the road's parts compared one by one."""
    out: dict[str, Any] = {}
    for key, value in step.items():
        if isinstance(value, dict):
            out |= _flat(value, f"{prefix}{key}.")
        else:
            out[f"{prefix}{key}"] = value
    return out


def field_changes(old: dict[str, Any], new: dict[str, Any]) -> list[FieldChange]:
    """Each key whose value differs between two steps (None where a step has no such key)."""
    a, b = _flat(old), _flat(new)
    keys = sorted(a.keys() | b.keys(), key=lambda k: (k != "kind", k))
    return [FieldChange(k, a.get(k), b.get(k)) for k in keys if a.get(k) != b.get(k)]


def plan_diff(old: dict[str, Any], new: dict[str, Any]) -> list[StepChange]:
    """The step edits from plan body `old` to plan body `new`, in the new plan's order."""
    before: list[dict[str, Any]] = old.get("steps", [])
    after: list[dict[str, Any]] = new.get("steps", [])

    matcher = SequenceMatcher(None, [_key(s) for s in before], [_key(s) for s in after], False)
    changes: list[StepChange] = []
    for tag, i1, i2, j1, j2 in matcher.get_opcodes():
        if tag == "equal":
            continue
        paired = min(i2 - i1, j2 - j1)
        for k in range(paired):
            i, j = i1 + k, j1 + k
            fields = field_changes(before[i], after[j])
            changes.append(StepChange("changed", i, j, after[j]["kind"], fields))
        for i in range(i1 + paired, i2):
            changes.append(
                StepChange("removed", i, None, before[i]["kind"], field_changes(before[i], {}))
            )
        for j in range(j1 + paired, j2):
            changes.append(
                StepChange("added", None, j, after[j]["kind"], field_changes({}, after[j]))
            )
    return _moves(changes, before, after)


def _key(step: dict[str, Any]) -> str:
    return json.dumps(step, sort_keys=True)


def _moves(
    changes: list[StepChange], before: list[dict[str, Any]], after: list[dict[str, Any]]
) -> list[StepChange]:
    """Each added step paired with a removed one of the same body (the first still unpaired)
    as one move, at the added step's place; the removed step's entry goes."""
    removed: dict[str, list[int]] = {}
    for c in changes:
        if c.change == "removed" and c.old_index is not None:
            removed.setdefault(_key(before[c.old_index]), []).append(c.old_index)
    moved: set[int] = set()
    out: list[StepChange] = []
    for c in changes:
        same = None  # the removed steps with an added step's body
        if c.change == "added" and c.new_index is not None:
            same = removed.get(_key(after[c.new_index]))
        if same:
            old_index = same.pop(0)
            moved.add(old_index)
            out.append(StepChange("moved", old_index, c.new_index, c.kind, []))
        else:
            out.append(c)
    return [c for c in out if not (c.change == "removed" and c.old_index in moved)]
