"""Request and response bodies. Physical checks (plans, vehicles, roads, limits) stay in the
physics and worker modules; these models check shape, and ranges the API alone knows."""

from __future__ import annotations

from datetime import datetime
from typing import Annotated, Any, Literal

from pydantic import AfterValidator, BaseModel, ConfigDict, Field, field_validator

from trackbench.bench.truth import FIELDS as TRUTH_FIELDS
from trackbench.contracts.calibration import SENSORS
from trackbench.loadsim.plant import Motor
from trackbench.physics.brakes import RPM_PER_RAD_S, BrakeSystem
from trackbench.store.models import as_utc
from trackbench.worker.settings import LINK_TIMEOUT_RANGE_S

ID_MAX = 2**63 - 1  # SQLite's INTEGER
Role = Literal["technician", "manager", "admin"]
TokenRole = Literal["technician", "manager", "admin", "bench"]  # bench: a bench agent's (issue 17)
NAME = r"^[A-Za-z0-9][A-Za-z0-9 ._-]{0,63}$"


def in_utc(value: datetime | None) -> datetime | None:
    """A time as the store keeps it: UTC (a naive one taken as UTC), within years 1–9999; a
    time whose UTC falls outside (0001-01-01T00:00+01:00) would overflow at the driver, and a
    naive and an aware time cannot be compared."""
    if value is None:
        return None
    try:
        return as_utc(value)
    except OverflowError:
        raise ValueError("a time within the years 1 to 9999 in UTC") from None


UtcTime = Annotated[datetime, AfterValidator(in_utc)]
STEPS_MAX = 1000  # steps in a plan


class Strict(BaseModel):
    model_config = ConfigDict(extra="forbid")


class FromRow(BaseModel):
    """An answer read from a store row's attributes (`Model.model_validate(row)`)."""

    model_config = ConfigDict(from_attributes=True)


class LoginIn(Strict):
    username: str = Field(min_length=1, max_length=64)
    password: str = Field(min_length=1, max_length=1024)


class LoginOut(BaseModel):
    access_token: str
    token_type: Literal["bearer"] = "bearer"
    username: str
    role: str
    expires_at: datetime


class Me(BaseModel):
    username: str
    role: str
    via: str
    rights: list[str]


class UserIn(Strict):
    username: str = Field(pattern=r"^[a-z][a-z0-9_.-]{1,63}$")
    password: str = Field(min_length=12, max_length=1024)
    role: Role


class UserPatch(Strict):
    role: Role | None = None
    active: bool | None = None
    password: str | None = Field(None, min_length=12, max_length=1024)


class UserOut(FromRow):
    id: int
    username: str
    role: str
    active: bool
    created_at: datetime


TOKEN_DAYS = 90  # issue 15: an API token's default lifetime


class TokenIn(Strict):
    name: str = Field(pattern=NAME)  # a bench token's name is its bench's
    role: TokenRole
    days: int = Field(TOKEN_DAYS, ge=1, le=3650, description="lifetime; it stops after it")


class TokenOut(FromRow):
    id: int
    name: str
    role: str
    created_at: datetime
    last_used_at: datetime | None = None
    revoked: bool = False
    expires_at: datetime | None = None
    token: str | None = Field(None, description="the secret, shown once at creation")


class LimitChange(Strict):
    warning: float | None = None
    critical: float | None = None
    delay_s: float | None = Field(None, ge=0, le=60)


class LimitsIn(Strict):
    """The bench's safety settings: its limits within their ratings, its link timeout."""

    limits: dict[str, LimitChange] = Field(default_factory=dict)
    link_timeout_s: float | None = Field(
        None,
        ge=LINK_TIMEOUT_RANGE_S[0],
        le=LINK_TIMEOUT_RANGE_S[1],
        description="no bench frame this long: the loop's safe state (the drive's own "
        "watchdog, 50 ms, bounds it)",
    )


class EStopResetIn(Strict):
    reason: str = Field(
        min_length=3, max_length=500, description="why the bench may move again (audited)"
    )


class VehicleIn(Strict):
    name: str = Field(pattern=NAME)
    parameters: dict[str, Any] = Field(
        default_factory=dict, description="overrides of the paper's Table 1 vehicle"
    )


class VehicleOut(FromRow):
    id: int
    name: str
    version: int
    parameters: dict[str, Any]
    created_by: str
    created_at: datetime


class InlinePlan(Strict):
    """A plan given in the request (a stored one's schemas: plan_schemas.py)."""

    name: str = Field("custom", pattern=NAME)
    steps: list[dict[str, Any]] = Field(min_length=1, max_length=STEPS_MAX)


_BRAKES = BrakeSystem()
SPEED_MAX_RPM = Motor().speed_limit_rad_s * RPM_PER_RAD_S  # no spindle turns faster


class BlendingIn(Strict):
    """Fig. 27 of the paper: the retarder alone above the upper speed, both brakes between, the
    mechanical brake alone below the lower; speeds of the emulated wheel, at the spindle. Their
    order is BrakeSystem's to check."""

    retarder_only_above_rpm: float = Field(
        _BRAKES.retarder_only_above_rpm, ge=0.0, le=SPEED_MAX_RPM
    )
    mechanical_only_below_rpm: float = Field(
        _BRAKES.mechanical_only_below_rpm, ge=0.0, le=SPEED_MAX_RPM
    )


class RunIn(Strict):
    plan: str | InlinePlan = Field(
        "paper", description="a stored plan's name, or a plan given inline"
    )
    stops: list[int] | None = Field(
        None, min_length=1, max_length=1000, description="run only these stops (from 1)"
    )
    bench_id: int | None = Field(None, ge=1, le=ID_MAX, description="default: the first bench")
    vehicle_id: int | None = Field(
        None, ge=1, le=ID_MAX, description="a vehicle version; default: the newest"
    )
    variant: Literal["a", "b", "c", "d"] = "d"
    period_s: float = Field(0.001, ge=1e-4, le=1e-2)
    blending: BlendingIn = Field(
        default_factory=BlendingIn, description="retarder / mechanical brake by wheel speed"
    )
    clock: Literal["lockstep", "realtime"] | None = Field(
        None,
        description="lockstep: the twin steps with the worker (a host stall pauses both, the "
        "same seed gives the same numbers); realtime: the bench's own clock. Default: lockstep "
        "on the twin; a hardware bench is always realtime",
    )
    pace: Literal["realtime", "max"] = Field(
        "realtime", description="lockstep only: paced to the wall clock, or as fast as it goes"
    )
    seed: int = Field(0, ge=0, le=2**32 - 1, description="the twin's sensor noise (lockstep)")
    twin_truth: Literal["default", "nominal"] | None = Field(
        None,
        description="lockstep and dry runs: the twin's hardware as built (default) or exactly "
        "the nominal models (nominal); unset: default",
    )
    twin_set: dict[str, float] = Field(
        default_factory=dict,
        max_length=len(TRUTH_FIELDS),
        description="lockstep and dry runs: deviations of the twin's hardware, {field: value}; "
        "fields: " + ", ".join(TRUTH_FIELDS),
    )
    dry_run: bool = False


class Progress(BaseModel):
    step: int
    steps: int
    step_kind: str | None = None
    elapsed_s: float  # test time: the holds left out
    remaining_s: float | None
    held: str | None = None  # "hold" (coming to rest) or "held" (at rest) while held


class RunOut(FromRow):
    id: int
    kind: str
    status: str
    bench_id: int
    vehicle_id: int
    plan_name: str
    roads: list[str]
    operator: str
    created_at: datetime
    started_at: datetime | None
    ended_at: datetime | None
    samples: int
    verdict: str | None
    outcome_detail: str
    settings: dict[str, Any]
    progress: Progress | None = None

    @field_validator("roads", mode="before")
    @classmethod
    def _roads(cls, value: Any) -> Any:
        """The store keeps a run's roads as ",horizontal,lateral," (a LIKE filter finds one)."""
        return [road for road in value.split(",") if road] if isinstance(value, str) else value


class RunList(BaseModel):
    items: list[RunOut]
    total: int
    limit: int
    offset: int


class RunDetail(RunOut):
    plan: dict[str, Any]
    results: list[Any]
    summary: dict[str, Any]

    @field_validator("results", "summary", mode="before")
    @classmethod
    def _none_empty(cls, value: Any, info: Any) -> Any:
        """A run not yet analysed has none of them stored: [] and {}."""
        if value is not None:
            return value
        return [] if info.field_name == "results" else {}


class EventOut(BaseModel):
    t_s: float
    kind: str
    cause: str
    detail: str
    value: float | None


class AlarmOut(FromRow):
    id: int
    bench_id: int
    run_id: int
    name: str = Field(description="the limit's name")
    channel: str
    level: str = Field(description="warning or critical")
    value: float | None = Field(description="the reading that raised it")
    bound: float = Field(description="the level it went beyond")
    unit: str
    start_t_s: float = Field(description="run time")
    end_t_s: float | None = Field(description="None while it lasts")
    started_at: datetime
    ended_at: datetime | None
    acked_by: str | None
    acked_at: datetime | None
    ack_comment: str


class AlarmList(BaseModel):
    items: list[AlarmOut]
    total: int
    limit: int
    offset: int


class AckIn(Strict):
    comment: str = Field(
        min_length=3, max_length=500, description="what was found and done (kept with the alarm)"
    )


class LaunchIn(Strict):
    calibration_override: str | None = Field(
        None,
        min_length=3,
        max_length=500,
        description="admins only: why the run may go with a sensor overdue for calibration "
        "(audited)",
    )


class CalibrationIn(Strict):
    sensor: Literal[*SENSORS]  # type: ignore[valid-type]
    calibrated_at: UtcTime
    due_at: UtcTime
    certificate: str = Field(
        min_length=1, max_length=128, description="the certificate's reference"
    )
    gain: float = Field(1.0, gt=0.5, lt=2.0, description="reading = gain · raw + offset")
    offset: float = Field(0.0, ge=-1e4, le=1e4, description="in the sensor's unit")


class QueueIn(Strict):
    run_id: int = Field(ge=1, le=ID_MAX, description="a created bench run of yours")
    any_bench: bool = Field(
        False, description="start on any bench of the run's kind (axle, twin or hardware)"
    )


class QueueMoveIn(Strict):
    position: int = Field(ge=1, le=ID_MAX, description="1: the head of the queue")


class QueueEntryOut(BaseModel):
    id: int
    run_id: int
    position: int
    owner: str
    plan_name: str
    bench_id: int | None = Field(description="None: any bench of `kind`")
    bench_name: str | None
    kind: str
    queued_at: datetime
    duration_s: float = Field(description="the run's step estimates added up")
    estimated_start_s: float | None = Field(
        description="seconds from now; None while no bench it fits can start anything"
    )
    estimated_bench_id: int | None
    waiting: str = Field(description="why it has not started, as of the scheduler's last look")


class QueueOut(BaseModel):
    items: list[QueueEntryOut]


class StopOrder(BaseModel):
    run_id: int | None
    status: str
    detail: str
