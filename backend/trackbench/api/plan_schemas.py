"""Bodies of the plan routes (routers/plans.py): plans, their versions and the diff of two.
A plan's steps are checked by worker/plan.py, not here: these models check only the shape."""

from __future__ import annotations

from datetime import datetime
from typing import Any, Literal

from pydantic import BaseModel, Field

from trackbench.api.schemas import NAME, STEPS_MAX, FromRow, Strict


class PlanIn(Strict):
    name: str = Field(pattern=NAME)
    steps: list[dict[str, Any]] = Field(min_length=1, max_length=STEPS_MAX)


class PlanOut(BaseModel):
    id: int
    name: str
    builtin: bool
    body: dict[str, Any] = Field(description="the newest version's")
    stops: int
    version: int = Field(description="the newest version (from 1)")
    created_by: str


class PlanCheckOut(BaseModel):
    """A plan that would save: what it holds (its faults are a 422, each step's named)."""

    steps: int
    stops: int
    body: dict[str, Any] = Field(description="as it would be saved: every key of each step")


class PlanVersionOut(BaseModel):
    version: int
    created_by: str
    created_at: datetime
    steps: int
    stops: int


class PlanVersionDetail(PlanVersionOut):
    body: dict[str, Any]


class FieldChangeOut(FromRow):
    field: str = Field(description="within the step: pressure_mpa, road.phi, …")
    old: Any = Field(description="None: the step had no such field (an added step)")
    new: Any = Field(description="None: the step has no such field (a removed step)")


class StepChangeOut(FromRow):
    change: Literal["added", "removed", "changed", "moved"]
    old_index: int | None = Field(description="in the old version, from 0; None: added")
    new_index: int | None = Field(description="in the new version, from 0; None: removed")
    kind: str
    fields: list[FieldChangeOut]


class PlanDiffOut(BaseModel):
    name: str
    from_version: int
    to_version: int
    changes: list[StepChangeOut] = Field(description="empty: the same steps")
