"""Shared pieces of the routers: the store and run manager of the app, the callers each route
admits (dependency aliases, defined here once), the audit log."""

from __future__ import annotations

from datetime import datetime
from typing import Annotated, Any

from fastapi import Depends, HTTPException, Path, Query, Request
from pydantic import AfterValidator
from sqlalchemy.orm import Session

from trackbench.api import auth
from trackbench.api.schemas import ID_MAX, in_utc
from trackbench.service.accounts import Principal
from trackbench.service.manager import RunManager
from trackbench.service.scheduler import Scheduler
from trackbench.store.db import Store
from trackbench.store.models import AuditEntry, Run

# SQLite's INTEGER: a larger id cannot exist, and must not reach the driver
Id = Annotated[int, Path(ge=1, le=ID_MAX)]
IdQuery = Annotated[int | None, Query(ge=1, le=ID_MAX)]


WhenQuery = Annotated[datetime | None, AfterValidator(in_utc), Query()]


def store(request: Request) -> Store:
    s: Store = request.app.state.store
    return s


def manager(request: Request) -> RunManager:
    m: RunManager = request.app.state.manager
    return m


def scheduler(request: Request) -> Scheduler:
    q: Scheduler = request.app.state.scheduler
    return q


StoreDep = Annotated[Store, Depends(store)]
ManagerDep = Annotated[RunManager, Depends(manager)]
SchedulerDep = Annotated[Scheduler, Depends(scheduler)]
Anyone = Annotated[Principal, Depends(auth.principal)]  # logged in, whatever the role
Reader = Annotated[Principal, auth.require("read")]
Configurer = Annotated[Principal, auth.require("configure")]
Launcher = Annotated[Principal, auth.require("launch")]
Admin = Annotated[Principal, auth.require("admin")]


def get_run(s: Session, run_id: int) -> Run:
    """The run, or 404."""
    run = s.get(Run, run_id)
    if run is None:
        raise not_found("run", run_id)
    return run


def audit(store_: Store, actor: str, action: str, target: str = "", **detail: Any) -> None:
    """One line of the audit log: who did what to what (launches, aborts, e-stops, logins …)."""
    with store_.session() as s:
        s.add(AuditEntry(actor=actor, action=action, target=target, detail=detail))


def not_found(what: str, key: object) -> HTTPException:
    return HTTPException(404, f"There is no {what} {key}.")
