"""Test plans: a list of steps, each with entry and exit conditions, on a mu-split road.

Steps (speeds are spindle speeds):

- `spin_up` to `speed_rpm`: entry at any speed with the brakes released; the motors close the
  speed loop; exit when both spindles are within `tolerance_rpm` for `settle_s`.
- `brake` at `pressure_mpa` until `until_rpm`: entry with both spindles above `until_rpm`; the
  load simulation runs and the brakes blend retarder and mechanical brake by spindle speed
  (Fig. 27); exit when both the vehicle model and the spindles are at or below `until_rpm`.
- `wait` for `duration_s`: motors off, brakes held at `hold_pressure_mpa`; exit on time.

Every step also ends, as a fault, when `timeout_s` runs out. The built-in plan `paper` is the
paper's Section 5.3: 1500 rpm → 0 at 1, 2 and 3 MPa on each Table 2 road, nine stops.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

from trackbench.contracts.plans import STANDSTILL_RPM, STEP_KINDS, Plan, PlanError, Step
from trackbench.physics.contract import ContractError, parse_road
from trackbench.physics.parameters import TABLE2_ROADS, Road


def paper_plan() -> Plan:
    """Section 5.3: from 1500 rpm to 0 at 1, 2, 3 MPa on the three Table 2 roads."""
    steps: list[Step] = []
    for road in ("horizontal", "longitudinal", "lateral"):
        for pressure in (1.0, 2.0, 3.0):
            steps += [
                Step("spin_up", speed_rpm=1500.0),
                Step("brake", pressure_mpa=pressure, until_rpm=0.0, road=TABLE2_ROADS[road]),
                Step("wait", duration_s=0.5),
            ]
    return Plan("paper", tuple(steps))


BUILT_IN = {"paper": paper_plan}

_STEP_KEYS = {
    "spin_up": ("kind", "speed_rpm", "tolerance_rpm", "settle_s", "timeout_s"),
    "brake": ("kind", "pressure_mpa", "until_rpm", "road", "timeout_s"),
    "wait": ("kind", "duration_s", "hold_pressure_mpa", "timeout_s"),
}
STEP_RANGES = {
    "speed_rpm": (STANDSTILL_RPM, 3000.0),  # the loading motor's speed limit
    "tolerance_rpm": (0.1, 100.0),
    "settle_s": (0.0, 60.0),
    "pressure_mpa": (0.0, 10.0),
    "until_rpm": (0.0, 3000.0),
    "duration_s": (0.0, 3600.0),
    "hold_pressure_mpa": (0.0, 10.0),
    "timeout_s": (0.1, 3600.0),
}


def parse_step(data: object, where: str) -> Step:
    """A Step from its JSON object; PlanError names the field."""
    if not isinstance(data, dict):
        raise PlanError(where, "expected a JSON object")
    kind = data.get("kind")
    if kind not in STEP_KINDS:
        raise PlanError(f"{where}.kind", f"expected one of {', '.join(STEP_KINDS)}, got {kind!r}")
    values: dict[str, Any] = {}
    for key, value in data.items():
        if key not in _STEP_KEYS[kind]:
            allowed = ", ".join(_STEP_KEYS[kind])
            raise PlanError(f"{where}.{key}", f"unknown key for a {kind} step; expected {allowed}")
        if key == "kind":
            continue
        if key == "road":
            try:
                values[key] = parse_road(value, f"{where}.road")
            except ContractError as exc:
                raise PlanError(exc.field, exc.reason) from None
            continue
        low, high = STEP_RANGES[key]
        ok = isinstance(value, int | float) and not isinstance(value, bool)
        if not (ok and math.isfinite(value) and low <= value <= high):
            raise PlanError(
                f"{where}.{key}", f"expected a number in [{low:g}, {high:g}], got {value!r}"
            )
        values[key] = float(value)
    return Step(kind, **values)


def parse_plan(data: object, name: str = "plan") -> Plan:
    """A Plan from {"name": …, "steps": [...]}; PlanError names the first fault (check_plan)."""
    plan, faults = check_plan(data, name)
    if plan is None:
        raise faults[0]
    return plan


def check_plan(data: object, name: str = "plan") -> tuple[Plan | None, list[PlanError]]:
    """The plan, or every fault parse_plan finds: each step's first (a step's check stops at
    its first fault), so that an editor marks each step's field at once."""
    if not isinstance(data, dict):
        return None, [PlanError("plan", "expected a JSON object with name and steps")]
    unknown = set(data) - {"name", "steps"}
    if unknown:
        return None, [PlanError(sorted(unknown)[0], "unknown key; expected name, steps")]
    steps = data.get("steps")
    if not isinstance(steps, list) or not steps:
        return None, [PlanError("steps", "expected a non-empty list of steps")]
    parsed: list[Step] = []
    faults: list[PlanError] = []
    for i, step in enumerate(steps):
        try:
            parsed.append(parse_step(step, f"steps[{i}]"))
        except PlanError as exc:
            faults.append(exc)
    if faults:
        return None, faults
    if not any(s.kind == "brake" for s in parsed):
        return None, [PlanError("steps", "expected at least one brake step")]
    return Plan(str(data.get("name", name)), tuple(parsed)), []


def step_defaults() -> dict[str, dict[str, Any]]:
    """A new step of each kind as plan_body writes it: its kind's keys and Step's defaults
    (what an editor starts a step from)."""
    return {kind: plan_body(Plan("", (Step(kind),)))["steps"][0] for kind in STEP_KINDS}


def road_body(road: Road) -> dict[str, Any]:
    return {"phi": list(road.phi), "alpha_deg": road.alpha_deg, "beta_deg": road.beta_deg}


def plan_body(plan: Plan) -> dict[str, Any]:
    """The plan as the JSON object parse_plan reads back (every key of each step's kind)."""
    steps = []
    for step in plan.steps:
        body: dict[str, Any] = {}
        for key in _STEP_KEYS[step.kind]:
            value = getattr(step, key)
            body[key] = road_body(value) if key == "road" else value
        steps.append(body)
    return {"name": plan.name, "steps": steps}


def select_stops(plan: Plan, numbers: list[int]) -> Plan:
    """The plan cut to some of its stops (numbered from 1): each brake step with the spin-ups
    since the previous brake step and the first wait after it."""
    brakes = [k for k, s in enumerate(plan.steps) if s.kind == "brake"]
    for n in numbers:
        if not 1 <= n <= len(brakes):
            raise PlanError("stops", f"stop numbers run from 1 to {len(brakes)}, got {n}")
    steps: list[Step] = []
    for n in sorted(set(numbers)):
        k = brakes[n - 1]
        begin = brakes[n - 2] + 1 if n > 1 else 0
        end = brakes[n] if n < len(brakes) else len(plan.steps)
        after = [s for s in plan.steps[k + 1 : end] if s.kind == "wait"][:1]
        before = [s for s in plan.steps[begin:k] if s.kind == "spin_up"]
        steps += [*before, plan.steps[k], *after]
    label = ",".join(str(n) for n in sorted(set(numbers)))
    return Plan(f"{plan.name} (stops {label})", tuple(steps))


def load_plan(spec: str) -> Plan:
    """A built-in plan by name, or a JSON file."""
    if spec in BUILT_IN:
        return BUILT_IN[spec]()
    try:
        data = json.loads(Path(spec).read_text(encoding="utf-8"))
    except OSError as exc:
        raise PlanError(
            "plan",
            f"expected a built-in plan ({', '.join(BUILT_IN)}) or a "
            f"readable JSON file, got {spec!r} ({exc.strerror})",
        ) from None
    except json.JSONDecodeError as exc:
        raise PlanError(
            "plan", f"{spec} is not valid JSON ({exc.msg} at line {exc.lineno})"
        ) from None
    return parse_plan(data, Path(spec).stem)
