"""Vehicles (versioned parameter sets), roads, the model contract, the constants
the dashboard draws and checks against, health (plans: plans.py)."""

from __future__ import annotations

import dataclasses
from typing import Annotated, Any

from fastapi import APIRouter, Body, Request
from sqlalchemy import func, select, text

from trackbench.analysis.export import unit_of
from trackbench.analysis.stop_result import ACCEPTANCE_LIMIT, CHANNELS, TABLE3, VERDICT_CHANNELS
from trackbench.api.deps import Configurer, Id, Reader, StoreDep, not_found
from trackbench.api.errors import unprocessable
from trackbench.api.schemas import BlendingIn, VehicleIn, VehicleOut
from trackbench.contracts.channels import CHANNELS as RECORDED
from trackbench.physics.contract import ContractError, evaluate_request, parse_vehicle
from trackbench.physics.parameters import TABLE2_ROADS, Vehicle
from trackbench.store.models import VehicleVersion
from trackbench.worker.plan import STEP_RANGES, road_body, step_defaults

router = APIRouter(tags=["catalog"])


def contract_error(exc: ContractError) -> Exception:
    """The physics contract's error as a 422 naming the same field."""
    return unprocessable(exc.field or "body", exc.reason)


# -- vehicles ---------------------------------------------------------------------------------
@router.get("/vehicles", response_model=list[VehicleOut])
def vehicles(_: Reader, db: StoreDep, name: str | None = None) -> list[VehicleOut]:
    """Every version of every vehicle (or of one name), newest first."""
    query = select(VehicleVersion).order_by(VehicleVersion.name, VehicleVersion.version.desc())
    if name is not None:
        query = query.where(VehicleVersion.name == name)
    with db.session() as s:
        return [VehicleOut.model_validate(v) for v in s.scalars(query)]


@router.get("/vehicles/defaults")
def vehicle_defaults(_: Reader) -> dict[str, Any]:
    """The parameters a vehicle has when not overridden (the paper's Table 1, and assumptions)."""
    return {
        f.name: getattr(Vehicle(), f.name)
        for f in dataclasses.fields(Vehicle)
        if f.name != "gravity_mps2"
    }


@router.get("/vehicles/{vehicle_id}", response_model=VehicleOut)
def vehicle(vehicle_id: Id, _: Reader, db: StoreDep) -> VehicleOut:
    with db.session() as s:
        row = s.get(VehicleVersion, vehicle_id)
        if row is None:
            raise not_found("vehicle version", vehicle_id)
        return VehicleOut.model_validate(row)


@router.post("/vehicles", response_model=VehicleOut, status_code=201)
def new_vehicle_version(body: VehicleIn, who: Configurer, db: StoreDep) -> VehicleOut:
    """A new version of the named vehicle (version 1 for a new name); old versions stay."""
    try:
        parse_vehicle(body.parameters, "parameters")
    except ContractError as exc:
        raise contract_error(exc) from None
    with db.session() as s:
        latest = s.scalar(
            select(func.max(VehicleVersion.version)).where(VehicleVersion.name == body.name)
        )
        row = VehicleVersion(
            name=body.name,
            version=(latest or 0) + 1,
            parameters=body.parameters,
            created_by=who.username,
        )
        s.add(row)
        s.flush()
        return VehicleOut.model_validate(row)


# -- roads ------------------------------------------------------------------------------------
@router.get("/roads")
def roads(_: Reader) -> dict[str, Any]:
    """The paper's Table 2 roads, as presets, and the ranges a road accepts."""
    return {
        "presets": {
            name: {**road_body(road), "kind": road.kind} for name, road in TABLE2_ROADS.items()
        },
        "kinds": ["horizontal", "longitudinal", "lateral", "combined"],
        "ranges": {"phi": [0.0, 1.5], "alpha_deg": [-45.0, 45.0], "beta_deg": [-45.0, 45.0]},
        "notes": "φ1 ≤ φ2 (side 1, left, is the low-adhesion side); slopes below 45° in magnitude",
    }


# -- the model and health ---------------------------------------------------------------------
@router.post("/model/evaluate")
def model_evaluate(_: Reader, request: Annotated[dict[str, Any], Body()]) -> dict[str, Any]:
    """One quasi-static state: the same contract as `trackbench model evaluate` (docs/model.md)."""
    try:
        return evaluate_request(request)
    except ContractError as exc:
        raise contract_error(exc) from None


@router.get("/constants")
def constants(_: Reader) -> dict[str, Any]:
    """What a client needs to draw and check a run as the server does, from the modules that
    own each figure: the acceptance limit and the paper's Table 3 (physics.md §5), the error
    and verdict channels, the default blending (paper Section 5.3), the ranges of plan steps
    and a new step of each kind, and every recorded channel with its unit."""
    return {
        "acceptance_limit": ACCEPTANCE_LIMIT,
        "table3": TABLE3,
        "error_channels": list(CHANNELS),
        "verdict_channels": list(VERDICT_CHANNELS),
        "blending": BlendingIn().model_dump(),
        "step_ranges": {name: list(bounds) for name, bounds in STEP_RANGES.items()},
        "step_defaults": step_defaults(),
        "channels": {name: unit_of(name) for name in RECORDED},
    }


@router.get("/health")
def health(request: Request, db: StoreDep) -> dict[str, Any]:
    """Liveness for supervisors and load balancers: no login needed, no secrets in it."""
    try:
        with db.session() as s:
            s.execute(text("SELECT 1"))
        database = "ok"
    except Exception as exc:  # report, never raise: health must answer
        database = f"error: {type(exc).__name__}"
    benches = {str(k): m.status.connected for k, m in request.app.state.monitors.items()}
    return {
        "status": "ok" if database == "ok" else "degraded",
        "database": database,
        "benches_connected": benches,
    }
