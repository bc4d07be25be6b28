"""What a first start creates: the admin, the built-in plans, the default vehicle and bench."""

from __future__ import annotations

import secrets

from sqlalchemy import select

from trackbench.api.auth import hash_password
from trackbench.store.db import Store
from trackbench.store.models import AuditEntry, BenchRow, PlanRow, User, VehicleVersion
from trackbench.worker.plan import BUILT_IN, plan_body

DEFAULT_VEHICLE = "paper-30t"  # physics.parameters.Vehicle's defaults: the paper's Table 1
DEFAULT_BENCH = "bench-1"


def ensure_admin(store: Store, password: str | None) -> str | None:
    """Create user `admin` if there is no user at all; returns the password when it was
    generated here (to print once), None otherwise. Only its argon2 hash is stored."""
    with store.session() as s:
        if s.scalar(select(User.id).limit(1)) is not None:
            return None
        generated = password is None
        password = password or secrets.token_urlsafe(12)
        s.add(User(username="admin", password_hash=hash_password(password), role="admin"))
        s.add(AuditEntry(actor="service", action="user_created", target="admin"))
    return password if generated else None


def ensure_catalog(store: Store, bus: str, axle: str, twin: bool) -> int:
    """Built-in plans, the default vehicle, and the bench (its bus as configured this start,
    and whether it is the embedded twin); returns the bench id."""
    with store.session() as s:
        for name, make in BUILT_IN.items():
            row = s.scalar(select(PlanRow).where(PlanRow.name == name))
            if row is None:
                s.add(
                    PlanRow(name=name, body=plan_body(make()), builtin=True, created_by="service")
                )
        if (
            s.scalar(select(VehicleVersion.id).where(VehicleVersion.name == DEFAULT_VEHICLE))
            is None
        ):
            s.add(
                VehicleVersion(name=DEFAULT_VEHICLE, version=1, parameters={}, created_by="service")
            )
        bench = s.scalar(select(BenchRow).where(BenchRow.name == DEFAULT_BENCH))
        if bench is None:
            bench = BenchRow(name=DEFAULT_BENCH, bus=bus, axle=axle, limits={})
            s.add(bench)
        bench.bus, bench.axle, bench.twin = bus, axle, twin
        s.flush()
        return bench.id
