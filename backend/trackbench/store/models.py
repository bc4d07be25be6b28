"""The tables. Every run keeps copies of what it ran with (plan, vehicle version, settings), so
editing a plan or a vehicle later never changes what an old run reports.

Samples live in `chunks`: one row per recorded second (or less, for the last), all channels of it
in one raw float64 BLOB with their names (samples.py), written as the run goes.
"""

from __future__ import annotations

from datetime import UTC, datetime
from typing import Any

from sqlalchemy import (
    JSON,
    Boolean,
    DateTime,
    Float,
    ForeignKey,
    Index,
    Integer,
    LargeBinary,
    String,
    Text,
    UniqueConstraint,
)
from sqlalchemy.engine import Dialect
from sqlalchemy.orm import DeclarativeBase, Mapped, mapped_column
from sqlalchemy.types import TypeDecorator


def utcnow() -> datetime:
    return datetime.now(UTC)


class UtcDateTime(TypeDecorator[datetime]):
    """Aware UTC datetimes both ways. SQLite keeps no offset: a plain DateTime stored an aware
    value's wall clock (a +02:00 time came back 2 h off) and reloaded it naive, while a fresh
    object held an aware one (and `<` between the two raises). Naive values are taken as UTC.
    The DDL is DateTime(timezone=True)'s."""

    impl = DateTime(timezone=True)
    cache_ok = True

    def process_bind_param(self, value: datetime | None, dialect: Dialect) -> datetime | None:
        return None if value is None else as_utc(value)

    def process_result_value(self, value: datetime | None, dialect: Dialect) -> datetime | None:
        return None if value is None else as_utc(value)


def as_utc(value: datetime) -> datetime:
    """A time in UTC; a naive one is taken as UTC (OverflowError where its UTC leaves the
    calendar)."""
    return value.replace(tzinfo=UTC) if value.tzinfo is None else value.astimezone(UTC)


class Base(DeclarativeBase):
    pass


ROLES = ("technician", "manager", "admin")
RUN_STATUSES = ("created", "starting", "running", "completed", "aborted", "failed", "interrupted")
RUN_KINDS = ("bench", "dry_run")


class User(Base):
    __tablename__ = "users"

    id: Mapped[int] = mapped_column(primary_key=True)
    username: Mapped[str] = mapped_column(String(64), unique=True)
    password_hash: Mapped[str] = mapped_column(String(255))  # argon2id
    role: Mapped[str] = mapped_column(String(16))
    active: Mapped[bool] = mapped_column(Boolean, default=True)
    created_at: Mapped[datetime] = mapped_column(UtcDateTime, default=utcnow)


class ApiToken(Base):
    """A long-lived token for automation; only its SHA-256 is kept."""

    __tablename__ = "api_tokens"

    id: Mapped[int] = mapped_column(primary_key=True)
    name: Mapped[str] = mapped_column(String(64))
    token_hash: Mapped[str] = mapped_column(String(64), unique=True)
    role: Mapped[str] = mapped_column(String(16))
    user_id: Mapped[int] = mapped_column(ForeignKey("users.id"))
    created_at: Mapped[datetime] = mapped_column(UtcDateTime, default=utcnow)
    last_used_at: Mapped[datetime | None] = mapped_column(UtcDateTime)
    revoked: Mapped[bool] = mapped_column(Boolean, default=False)
    expires_at: Mapped[datetime | None] = mapped_column(UtcDateTime)  # None: never (none new)


class Session(Base):
    """A login: the bearer token and the browser's cookie carry the same secret (hashed here)."""

    __tablename__ = "sessions"

    id: Mapped[int] = mapped_column(primary_key=True)
    token_hash: Mapped[str] = mapped_column(String(64), unique=True)
    user_id: Mapped[int] = mapped_column(ForeignKey("users.id"))
    created_at: Mapped[datetime] = mapped_column(UtcDateTime, default=utcnow)
    expires_at: Mapped[datetime] = mapped_column(UtcDateTime)
    last_seen_at: Mapped[datetime | None] = mapped_column(UtcDateTime, default=utcnow)


class AuditEntry(Base):
    __tablename__ = "audit"

    id: Mapped[int] = mapped_column(primary_key=True)
    at: Mapped[datetime] = mapped_column(UtcDateTime, default=utcnow, index=True)
    actor: Mapped[str] = mapped_column(String(64))
    action: Mapped[str] = mapped_column(String(32))  # login, launch, abort, estop, limits, …
    target: Mapped[str] = mapped_column(String(128), default="")
    detail: Mapped[dict[str, Any]] = mapped_column(JSON, default=dict)


class BenchRow(Base):
    __tablename__ = "benches"

    id: Mapped[int] = mapped_column(primary_key=True)
    name: Mapped[str] = mapped_column(String(64), unique=True)
    bus: Mapped[str] = mapped_column(Text)  # a BusConfig spec (key=value,… or JSON)
    axle: Mapped[str] = mapped_column(String(16), default="rigid")
    # the digital twin (lockstep or realtime clock) rather than hardware (realtime only)
    twin: Mapped[bool] = mapped_column(Boolean, default=False)
    # no bench frame this long: the loop's safe state (a safety setting: admin only, in range)
    link_timeout_s: Mapped[float] = mapped_column(Float, default=0.02)
    limits: Mapped[dict[str, Any]] = mapped_column(JSON, default=dict)  # overrides by limit name
    created_at: Mapped[datetime] = mapped_column(UtcDateTime, default=utcnow)


class VehicleVersion(Base):
    """One version of a named vehicle parameter set; a new edit is a new row, never an update."""

    __tablename__ = "vehicles"
    __table_args__ = (UniqueConstraint("name", "version"),)

    id: Mapped[int] = mapped_column(primary_key=True)
    name: Mapped[str] = mapped_column(String(64))
    version: Mapped[int] = mapped_column(Integer)
    parameters: Mapped[dict[str, Any]] = mapped_column(JSON)  # overrides of physics Vehicle
    created_by: Mapped[str] = mapped_column(String(64), default="")
    created_at: Mapped[datetime] = mapped_column(UtcDateTime, default=utcnow)


class PlanRow(Base):
    """A named plan; `body` is its newest version's (what a run of the name runs)."""

    __tablename__ = "plans"

    id: Mapped[int] = mapped_column(primary_key=True)
    name: Mapped[str] = mapped_column(String(64), unique=True)
    body: Mapped[dict[str, Any]] = mapped_column(JSON)  # {"name", "steps": [...]} (worker/plan.py)
    builtin: Mapped[bool] = mapped_column(Boolean, default=False)
    created_by: Mapped[str] = mapped_column(String(64), default="")
    created_at: Mapped[datetime] = mapped_column(UtcDateTime, default=utcnow)


class PlanVersion(Base):
    """One saved version of a plan (from 1); a save is a new row, never an update, so every
    version stays to read and diff."""

    __tablename__ = "plan_versions"
    __table_args__ = (UniqueConstraint("plan_id", "version"),)

    id: Mapped[int] = mapped_column(primary_key=True)
    plan_id: Mapped[int] = mapped_column(ForeignKey("plans.id"))
    version: Mapped[int] = mapped_column(Integer)
    body: Mapped[dict[str, Any]] = mapped_column(JSON)
    created_by: Mapped[str] = mapped_column(String(64), default="")
    created_at: Mapped[datetime] = mapped_column(UtcDateTime, default=utcnow)


class Run(Base):
    __tablename__ = "runs"
    __table_args__ = (
        Index("ix_runs_created", "created_at"),
        Index("ix_runs_bench_created", "bench_id", "created_at"),
        Index("ix_runs_status_created", "status", "created_at"),
        Index("ix_runs_verdict_created", "verdict", "created_at"),
        Index("ix_runs_operator_created", "operator", "created_at"),
    )

    id: Mapped[int] = mapped_column(primary_key=True)
    kind: Mapped[str] = mapped_column(String(16), default="bench")
    bench_id: Mapped[int] = mapped_column(ForeignKey("benches.id"))
    vehicle_id: Mapped[int] = mapped_column(ForeignKey("vehicles.id"))
    plan_name: Mapped[str] = mapped_column(String(64))
    plan: Mapped[dict[str, Any]] = mapped_column(JSON)  # the exact plan body it ran
    roads: Mapped[str] = mapped_column(String(128), default="")  # ",horizontal,lateral," (filter)
    settings: Mapped[dict[str, Any]] = mapped_column(JSON, default=dict)  # variant, period_s, …
    status: Mapped[str] = mapped_column(String(16), default="created")
    operator: Mapped[str] = mapped_column(String(64), default="")
    created_at: Mapped[datetime] = mapped_column(UtcDateTime, default=utcnow)
    started_at: Mapped[datetime | None] = mapped_column(UtcDateTime)
    ended_at: Mapped[datetime | None] = mapped_column(UtcDateTime)
    step_index: Mapped[int] = mapped_column(Integer, default=-1)  # the step running (0-based)
    steps_total: Mapped[int] = mapped_column(Integer, default=0)
    samples: Mapped[int] = mapped_column(Integer, default=0)
    verdict: Mapped[str | None] = mapped_column(String(16))  # contracts/verdict.py, once ended
    outcome_detail: Mapped[str] = mapped_column(Text, default="")
    summary: Mapped[dict[str, Any]] = mapped_column(JSON, default=dict)  # loop, bus figures
    results: Mapped[list[Any]] = mapped_column(JSON, default=list)  # per stop E_max, verdict


class QueueEntry(Base):
    """A created run waiting for its bench (`bench_id`) or for any bench of its `kind`
    (bench None); smaller `position` first (service/scheduler.py starts it)."""

    __tablename__ = "queue"

    id: Mapped[int] = mapped_column(primary_key=True)
    run_id: Mapped[int] = mapped_column(ForeignKey("runs.id", ondelete="CASCADE"), unique=True)
    bench_id: Mapped[int | None] = mapped_column(ForeignKey("benches.id"), nullable=True)
    kind: Mapped[str] = mapped_column(String(32))  # service/queue.py bench_kind, e.g. rigid/twin
    position: Mapped[int] = mapped_column(Integer, index=True)
    owner: Mapped[str] = mapped_column(String(64))
    queued_at: Mapped[datetime] = mapped_column(UtcDateTime, default=utcnow)
    waiting: Mapped[str] = mapped_column(Text, default="")  # why it has not started yet


class AlarmRow(Base):
    """One alarm of a run (issue 18): a limit's level on one side from its start to its end
    (the channel back, a higher level, or the run's end), and who acknowledged it."""

    __tablename__ = "alarms"
    __table_args__ = (
        Index("ix_alarms_bench_started", "bench_id", "started_at"),
        Index("ix_alarms_run", "run_id", "start_t_s"),
    )

    id: Mapped[int] = mapped_column(primary_key=True)
    bench_id: Mapped[int] = mapped_column(ForeignKey("benches.id"))
    run_id: Mapped[int] = mapped_column(ForeignKey("runs.id", ondelete="CASCADE"))
    name: Mapped[str] = mapped_column(String(32))  # the limit's
    channel: Mapped[str] = mapped_column(String(64))  # e.g. speed_rpm_left
    level: Mapped[str] = mapped_column(String(8))  # warning, critical
    value: Mapped[float | None] = mapped_column(Float)  # the reading that raised it
    bound: Mapped[float] = mapped_column(Float)  # the level it went beyond
    unit: Mapped[str] = mapped_column(String(16))
    start_t_s: Mapped[float] = mapped_column(Float)  # run time
    end_t_s: Mapped[float | None] = mapped_column(Float)
    started_at: Mapped[datetime] = mapped_column(UtcDateTime, default=utcnow)
    ended_at: Mapped[datetime | None] = mapped_column(UtcDateTime)
    acked_by: Mapped[str | None] = mapped_column(String(64))
    acked_at: Mapped[datetime | None] = mapped_column(UtcDateTime)
    ack_comment: Mapped[str] = mapped_column(Text, default="")


class CalibrationRow(Base):
    """One calibration of one sensor of a bench (issue 18): its certificate, who did it, the
    gain and offset measured (applied to the raw readings), and when the next is due. A new
    calibration is a new row; the newest by `calibrated_at` is the sensor's."""

    __tablename__ = "calibrations"
    __table_args__ = (Index("ix_calibrations_sensor", "bench_id", "sensor", "calibrated_at"),)

    id: Mapped[int] = mapped_column(primary_key=True)
    bench_id: Mapped[int] = mapped_column(ForeignKey("benches.id"))
    sensor: Mapped[str] = mapped_column(String(32))  # contracts/calibration.py SENSORS
    calibrated_at: Mapped[datetime] = mapped_column(UtcDateTime)
    due_at: Mapped[datetime] = mapped_column(UtcDateTime)
    certificate: Mapped[str] = mapped_column(String(128))
    by: Mapped[str] = mapped_column(String(64))
    gain: Mapped[float] = mapped_column(Float)
    offset: Mapped[float] = mapped_column(Float)
    created_at: Mapped[datetime] = mapped_column(UtcDateTime, default=utcnow)


class ChunkRow(Base):
    """Consecutive samples of a run, all channels, raw float64 channel-major, with the channel
    names they were written with (store/samples.py)."""

    __tablename__ = "chunks"
    __table_args__ = (UniqueConstraint("run_id", "seq"),)

    id: Mapped[int] = mapped_column(primary_key=True)
    run_id: Mapped[int] = mapped_column(ForeignKey("runs.id", ondelete="CASCADE"))
    seq: Mapped[int] = mapped_column(Integer)
    t0_s: Mapped[float] = mapped_column(Float)
    t1_s: Mapped[float] = mapped_column(Float)
    samples: Mapped[int] = mapped_column(Integer)
    channels: Mapped[int] = mapped_column(Integer)
    # comma-separated, in column order; NULL only on rows of a table before migration 0004
    channel_names: Mapped[str | None] = mapped_column(Text, nullable=True)
    data: Mapped[bytes] = mapped_column(LargeBinary)


class EventRow(Base):
    __tablename__ = "events"
    __table_args__ = (Index("ix_events_run", "run_id", "t_s"),)

    id: Mapped[int] = mapped_column(primary_key=True)
    run_id: Mapped[int] = mapped_column(ForeignKey("runs.id", ondelete="CASCADE"))
    t_s: Mapped[float] = mapped_column(Float)
    kind: Mapped[str] = mapped_column(String(16))  # step, alarm, safe_state, end, service
    cause: Mapped[str] = mapped_column(String(64))
    detail: Mapped[str] = mapped_column(Text, default="")
    value: Mapped[float | None] = mapped_column(Float)
