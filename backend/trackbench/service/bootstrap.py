"""What a first start creates: the admin, the built-in plans, the default vehicle, the benches."""

from __future__ import annotations

import os
import secrets
from pathlib import Path

from sqlalchemy import select

from trackbench.service.accounts import hash_password
from trackbench.service.plans import add_plan
from trackbench.store.db import Store
from trackbench.store.models import AuditEntry, BenchRow, PlanRow, User, VehicleVersion
from trackbench.worker.plan import BUILT_IN, plan_body

DEFAULT_VEHICLE = "paper-30t"  # physics.parameters.Vehicle's defaults: the paper's Table 1


PASSWORD_FILE = "first-admin-password"  # in the data directory, mode 0600


def ensure_admin(store: Store, password: str | None, data_dir: Path) -> Path | None:
    """Create user `admin` if there is no user at all. A password generated here goes to a file
    only this account may read (not to stdout, and so not to logs: issue 15); its path is
    returned, None otherwise. Only the argon2 hash is stored."""
    with store.session() as s:
        if s.scalar(select(User.id).limit(1)) is not None:
            return None
        generated = password is None
        password = password or secrets.token_urlsafe(12)
        s.add(User(username="admin", password_hash=hash_password(password), role="admin"))
        s.add(AuditEntry(actor="service", action="user_created", target="admin"))
    if not generated:
        return None
    path = data_dir / PASSWORD_FILE
    path.unlink(missing_ok=True)  # a left-over of a deleted database
    descriptor = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    with os.fdopen(descriptor, "w") as file:
        file.write(password + "\n")
    return path


def bench_name(number: int) -> str:
    """The name of the service's `number`-th bench (from 1): bench-1, bench-2, …"""
    return f"bench-{number}"


def ensure_catalog(store: Store) -> None:
    """The built-in plans and the default vehicle."""
    with store.session() as s:
        for name, make in BUILT_IN.items():
            row = s.scalar(select(PlanRow).where(PlanRow.name == name))
            if row is None:
                add_plan(s, name, plan_body(make()), "service", builtin=True)
        if (
            s.scalar(select(VehicleVersion.id).where(VehicleVersion.name == DEFAULT_VEHICLE))
            is None
        ):
            s.add(
                VehicleVersion(name=DEFAULT_VEHICLE, version=1, parameters={}, created_by="service")
            )


def ensure_bench(store: Store, name: str, bus: str, axle: str, twin: bool) -> int:
    """The bench `name`, with its bus as configured this start and whether it is an embedded
    twin (its limits kept from before); returns its id."""
    with store.session() as s:
        bench = s.scalar(select(BenchRow).where(BenchRow.name == name))
        if bench is None:
            bench = BenchRow(name=name, bus=bus, axle=axle, limits={})
            s.add(bench)
        bench.bus, bench.axle, bench.twin = bus, axle, twin
        s.flush()
        return bench.id
