"""Test plans and their versions (issue 18's plan editor): list, read, check without saving,
save as a new version, every version and the step diff of two. A plan's faults are a 422
naming each step's field, by the worker's own rules (worker/plan.py check_plan)."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, HTTPException, Query
from sqlalchemy import select
from sqlalchemy.exc import IntegrityError
from sqlalchemy.orm import Session

from trackbench.api.deps import Configurer, Id, Reader, StoreDep, audit, not_found
from trackbench.api.errors import unprocessable, unprocessable_each
from trackbench.api.plan_schemas import (
    PlanCheckOut,
    PlanDiffOut,
    PlanIn,
    PlanOut,
    PlanVersionDetail,
    PlanVersionOut,
    StepChangeOut,
)
from trackbench.api.schemas import ID_MAX
from trackbench.contracts.plans import Plan
from trackbench.service import plans
from trackbench.store.models import PlanRow, PlanVersion
from trackbench.worker.plan import check_plan, plan_body
from trackbench.worker.plan_diff import plan_diff

router = APIRouter(prefix="/plans", tags=["plans"])


def _stops(body: dict[str, object]) -> int:
    steps = body.get("steps")
    return sum(1 for s in steps if s.get("kind") == "brake") if isinstance(steps, list) else 0


def _plan_out(p: PlanRow, version: int) -> PlanOut:
    return PlanOut(
        id=p.id,
        name=p.name,
        builtin=p.builtin,
        body=p.body,
        stops=_stops(p.body),
        version=version,
        created_by=p.created_by,
    )


def _version_out(v: PlanVersion) -> PlanVersionOut:
    return PlanVersionOut(
        version=v.version,
        created_by=v.created_by,
        created_at=v.created_at,
        steps=len(v.body.get("steps", [])),
        stops=_stops(v.body),
    )


def _checked(body: PlanIn) -> Plan:
    """The plan, or a 422 naming every step's fault."""
    plan, faults = check_plan(body.model_dump(), body.name)
    if plan is None:
        raise unprocessable_each([(f.field, f.reason) for f in faults])
    return plan


def _row(s: Session, name: str) -> PlanRow:
    row = s.scalar(select(PlanRow).where(PlanRow.name == name))
    if row is None:
        raise not_found("plan", name)
    return row


def _version(s: Session, row: PlanRow, number: int) -> PlanVersion:
    found = plans.version(s, row.id, number)
    if found is None:
        raise not_found(f"version of the plan {row.name}", number)
    return found


@router.get("", response_model=list[PlanOut])
def plan_list(_: Reader, db: StoreDep) -> list[PlanOut]:
    """Every plan with its newest version, the built-in ones first."""
    with db.session() as s:
        newest = plans.newest_versions(s)
        rows = s.scalars(select(PlanRow).order_by(PlanRow.builtin.desc(), PlanRow.name))
        return [_plan_out(p, newest.get(p.id, 0)) for p in rows]


@router.post("/validate", response_model=PlanCheckOut)
def validate(body: PlanIn, _: Configurer) -> PlanCheckOut:
    """Check a plan as a save would, saving nothing: the editor's check of each field."""
    plan = _checked(body)
    return PlanCheckOut(steps=len(plan.steps), stops=len(plan.stops), body=plan_body(plan))


@router.get("/{name}", response_model=PlanOut)
def plan(name: str, _: Reader, db: StoreDep) -> PlanOut:
    with db.session() as s:
        row = _row(s, name)
        return _plan_out(row, plans.newest_version(s, row.id))


@router.put(
    "/{name}",
    response_model=PlanOut,
    responses={403: {"description": "another's"}, 409: {"description": "built in"}},
)
def save_plan(name: str, body: PlanIn, who: Configurer, db: StoreDep) -> PlanOut:
    """Save a plan as its next version (version 1 for a new name; the same body saves nothing
    and answers the newest). Built-in plans cannot change, another's plan only an admin may;
    runs keep the plan and version they ran. Audited with the version made."""
    if body.name != name:
        raise unprocessable("name", f"must equal the plan in the path ({name!r})")
    saved = plan_body(_checked(body))
    try:
        with db.session() as s:
            row, version = plans.save(s, name, saved, who)
            out = _plan_out(row, version)
    except plans.BuiltInError as exc:
        raise HTTPException(409, str(exc)) from None
    except plans.NotYoursError as exc:
        raise HTTPException(403, str(exc)) from None
    except IntegrityError:  # another save of the same name won the race for the number
        raise HTTPException(409, f"The plan {name} was saved meanwhile: reload it.") from None
    audit(db, who.username, "plan_saved", name, version=version)
    return out


@router.get("/{name}/versions", response_model=list[PlanVersionOut])
def plan_versions(name: str, _: Reader, db: StoreDep) -> list[PlanVersionOut]:
    """Every version of the plan, newest first."""
    with db.session() as s:
        return [_version_out(v) for v in plans.versions(s, _row(s, name).id)]


@router.get("/{name}/versions/{number}", response_model=PlanVersionDetail)
def plan_version(name: str, number: Id, _: Reader, db: StoreDep) -> PlanVersionDetail:
    with db.session() as s:
        found = _version(s, _row(s, name), number)
        return PlanVersionDetail(**_version_out(found).model_dump(), body=found.body)


@router.get("/{name}/diff", response_model=PlanDiffOut)
def diff(
    name: str,
    _: Reader,
    db: StoreDep,
    old: Annotated[int, Query(alias="from", ge=1, le=ID_MAX)],
    new: Annotated[int, Query(alias="to", ge=1, le=ID_MAX)],
) -> PlanDiffOut:
    """The steps added, removed and changed (each changed field old → new) from version
    `from` to version `to`."""
    with db.session() as s:
        row = _row(s, name)
        before, after = _version(s, row, old).body, _version(s, row, new).body
    changes = [StepChangeOut.model_validate(c) for c in plan_diff(before, after)]
    return PlanDiffOut(name=name, from_version=old, to_version=new, changes=changes)
