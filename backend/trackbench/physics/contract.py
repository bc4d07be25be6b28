"""The `model evaluate` contract: one JSON object in, one out (the CLI and the REST API share it).

Input:  {"vehicle": {...overrides...}, "road": {"phi": [φ1, φ2], "alpha_deg": α, "beta_deg": β},
         "brake_force_n": [F_μ1, F_μ2], "speed_mps": v}
Output: normal loads, adhesion limits, ground braking forces, locking, x0, y0, λ, M_μ, M_μβ,
        F1, F2, R (null when straight), T_d and `warnings`; quantities the model cannot give
        outside its range are null. Bad input raises `ContractError` naming the field.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from dataclasses import fields
from typing import Any

import numpy as np

from trackbench.physics.parameters import Road, Vehicle
from trackbench.physics.quasistatic import LOCK_BOTH, LOCK_SIDE1, QuasiStatic, evaluate
from trackbench.physics.validation import ParameterError

#: Vehicle keys a request may override (all of Vehicle but the gravity constant).
VEHICLE_KEYS = tuple(f.name for f in fields(Vehicle) if f.name != "gravity_mps2")
ROAD_KEYS = ("phi", "alpha_deg", "beta_deg")
REQUEST_KEYS = ("vehicle", "road", "brake_force_n", "speed_mps")
WARNINGS = ("lateral_sliding", "partial_contact", "rollover")
_LOCK_NAMES = {LOCK_SIDE1: "side1", LOCK_BOTH: "both"}


class ContractError(ValueError):
    """Bad input: `field` is the dotted path of the offending key, the message one sentence."""

    def __init__(self, field: str, expected: str, got: object | None = None) -> None:
        self.field = field
        self.reason = f"expected {expected}" + ("" if got is None else f", got {_show(got)}")
        super().__init__(f"{field}: {self.reason}")


class UnknownKeyError(ContractError):
    """A key the contract does not define (a typo would otherwise be silently ignored)."""

    def __init__(self, field: str, allowed: tuple[str, ...]) -> None:
        super().__init__(field, "one of " + ", ".join(allowed))
        self.reason = "unknown key; " + self.reason
        self.args = (f"{field}: {self.reason}",)


def _show(value: object) -> str:
    if isinstance(value, str):
        return repr(value)
    try:
        return json.dumps(value, ensure_ascii=False, allow_nan=True)
    except (TypeError, ValueError):
        return repr(value)


def _is_number(value: object) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


def _object(value: object, field: str, allowed: tuple[str, ...]) -> Mapping[str, Any]:
    if not isinstance(value, Mapping):
        raise ContractError(field or "input", "a JSON object", value)
    for key in value:
        if key not in allowed:
            where = f"{field}.{key}" if field else str(key)
            raise UnknownKeyError(where, allowed)
    return value


def _number(value: object, field: str) -> float:
    if not _is_number(value):
        raise ContractError(field, "a finite number", value)
    return float(value)  # type: ignore[arg-type]


def _pair(value: object, field: str) -> list[float]:
    if not (isinstance(value, list) and len(value) == 2):
        raise ContractError(field, "a list of two numbers [side 1, side 2]", value)
    return [_number(v, f"{field}[{i}]") for i, v in enumerate(value)]


def parse_vehicle(overrides: object, field: str = "vehicle") -> Vehicle:
    """A Vehicle from a JSON object of overrides (defaults for every key left out)."""
    data = _object(overrides, field, VEHICLE_KEYS)
    values: dict[str, Any] = {}
    for key, value in data.items():
        if key == "lateral_resistance":
            values[key] = tuple(_pair(value, f"{field}.{key}"))
        elif key == "yaw_inertia_kgm2" and value is None:
            values[key] = None
        else:
            values[key] = _number(value, f"{field}.{key}")
    try:
        return Vehicle(**values)
    except ParameterError as exc:
        raise ContractError(f"{field}.{exc.field}", exc.expected, exc.got) from None


def parse_road(spec: object, field: str = "road") -> Road:
    """A Road from {"phi": [φ1, φ2], "alpha_deg": α, "beta_deg": β} (Table 2 defaults)."""
    data = _object(spec, field, ROAD_KEYS)
    values: dict[str, Any] = {}
    if "phi" in data:
        values["phi"] = tuple(_pair(data["phi"], f"{field}.phi"))
    for key in ("alpha_deg", "beta_deg"):
        if key in data:
            values[key] = _number(data[key], f"{field}.{key}")
    try:
        return Road(**values)
    except ParameterError as exc:
        raise ContractError(f"{field}.{exc.field}", exc.expected, exc.got) from None


def evaluate_request(request: object) -> dict[str, Any]:
    """Validate a request, evaluate it, and return the response object of the contract."""
    data = _object(request, "", REQUEST_KEYS)
    vehicle = parse_vehicle(data.get("vehicle", {}))
    road = parse_road(data.get("road", {}))
    for key in ("brake_force_n", "speed_mps"):
        if key not in data:
            raise ContractError(key, "a value: the state to evaluate has no default")
    forces = _pair(data["brake_force_n"], "brake_force_n")
    for i, force in enumerate(forces):
        if force < 0:
            raise ContractError(f"brake_force_n[{i}]", "a brake force ≥ 0 N", force)
    speed = _number(data["speed_mps"], "speed_mps")
    if speed < 0:
        raise ContractError("speed_mps", "a speed ≥ 0 m/s", speed)
    return response(evaluate(vehicle, road, (forces[0], forces[1]), speed))


def _value(x: np.ndarray) -> float | None:
    v = float(x)
    return None if math.isnan(v) else v


def response(q: QuasiStatic) -> dict[str, Any]:
    """The contract's output object for one evaluated state (0-d arrays)."""
    warnings = [name for name in WARNINGS if bool(getattr(q, name))]
    loads_known = not bool(q.rollover)
    radius = _value(q.radius)
    lam = _value(q.lam)
    return {
        "normal_load_n": [_value(q.normal_load1), _value(q.normal_load2)],
        "adhesion_limit_n": [_value(q.adhesion_limit1), _value(q.adhesion_limit2)],
        "ground_brake_force_n": [_value(q.ground_brake1), _value(q.ground_brake2)],
        "locked": [bool(q.locked1), bool(q.locked2)] if loads_known else [None, None],
        "lock_first": _LOCK_NAMES.get(int(q.lock_first), "side2") if loads_known else None,
        "beta_critical_deg": math.degrees(float(q.beta_critical)),
        "x0_m": float(q.x0),
        "y0_m": float(q.y0),
        "lambda_m": None if lam is None else abs(lam),
        "steering_moment_nm": _value(q.steering_moment),
        "steering_moment_total_nm": _value(q.steering_moment_total),
        "resultant_force_n": [_value(q.resultant1), _value(q.resultant2)],
        "radius_m": None if radius is None or math.isinf(radius) else radius,
        "transfer_torque_nm": _value(q.transfer_torque),
        "warnings": warnings,
    }
