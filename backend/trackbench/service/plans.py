"""Stored plans and their versions (issue 18): a save adds the next version and makes it the
plan's body (what a run of the plan's name runs), unless the body is the newest version's
already; no version is ever changed or deleted, so every run's plan version can be read and
diffed. Built-in plans are read-only; a plan is its author's, or an admin's, to change."""

from __future__ import annotations

from typing import Any

from sqlalchemy import func, select
from sqlalchemy.orm import Session

from trackbench.service.accounts import Principal
from trackbench.store.models import PlanRow, PlanVersion


class BuiltInError(Exception):
    """A built-in plan cannot change (a 409 with the sentence)."""


class NotYoursError(Exception):
    """Another's plan: only they or an admin may change it (a 403 with the sentence)."""


def add_plan(s: Session, name: str, body: dict[str, Any], by: str, builtin: bool) -> PlanRow:
    """A new plan with `body` as its version 1."""
    row = PlanRow(name=name, body=body, builtin=builtin, created_by=by)
    s.add(row)
    s.flush()
    s.add(PlanVersion(plan_id=row.id, version=1, body=body, created_by=by))
    return row


def save(s: Session, name: str, body: dict[str, Any], who: Principal) -> tuple[PlanRow, int]:
    """The plan `name` with `body` as its newest version, and that version's number: the next
    one, or the newest's when its body is the same (a save without an edit adds nothing)."""
    row = s.scalar(select(PlanRow).where(PlanRow.name == name).with_for_update())
    if row is None:
        return add_plan(s, name, body, who.username, builtin=False), 1
    if row.builtin:
        raise BuiltInError(f"The plan {name} is built in; save it under another name.")
    if not who.owns(row.created_by):
        raise NotYoursError(
            f"The plan {name} is {row.created_by}'s: save yours under another name."
        )
    newest = newest_version(s, row.id)
    if row.body == body:
        return row, newest
    row.body = body
    s.add(PlanVersion(plan_id=row.id, version=newest + 1, body=body, created_by=who.username))
    s.flush()
    return row, newest + 1


def newest_version(s: Session, plan_id: int) -> int:
    return (
        s.scalar(select(func.max(PlanVersion.version)).where(PlanVersion.plan_id == plan_id)) or 0
    )


def newest_versions(s: Session) -> dict[int, int]:
    """Each plan's newest version number, by plan id."""
    query = select(PlanVersion.plan_id, func.max(PlanVersion.version)).group_by(PlanVersion.plan_id)
    return {plan_id: version for plan_id, version in s.execute(query)}


def versions(s: Session, plan_id: int) -> list[PlanVersion]:
    """Every version of a plan, newest first."""
    query = select(PlanVersion).where(PlanVersion.plan_id == plan_id)
    return list(s.scalars(query.order_by(PlanVersion.version.desc())))


def version(s: Session, plan_id: int, number: int) -> PlanVersion | None:
    query = select(PlanVersion).where(PlanVersion.plan_id == plan_id, PlanVersion.version == number)
    return s.scalar(query)
