"""A run from its request: the plan resolved, the bench, vehicle and clock chosen, the twin's
truth and seed set, the service's caps checked and the step estimates computed, then stored as
"created" (the API's POST /runs and `dry-run`; `RunManager.launch` starts it).

Every refusal is one `FieldError` naming the request's field, which the API answers as a 422.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from sqlalchemy import select
from sqlalchemy.orm import Session

from trackbench.bench.truth import TwinTruth, run_seed, split_seed, truth_of
from trackbench.contracts.plans import Plan, PlanError
from trackbench.pacing import Clock, Pace
from trackbench.physics.brakes import with_blending
from trackbench.physics.validation import ParameterError
from trackbench.service.admission import CapError, check_caps, run_settings
from trackbench.service.manager import RunManager
from trackbench.service.plans import newest_version
from trackbench.store.models import BenchRow, PlanRow, Run, VehicleVersion
from trackbench.worker.plan import parse_plan, plan_body, select_stops


class FieldError(ValueError):
    """A request refused: `field` (a dotted path in the request) and why."""

    def __init__(self, field_name: str, reason: str) -> None:
        super().__init__(f"{field_name}: {reason}")
        self.field = field_name
        self.reason = reason


@dataclass(frozen=True)
class RunRequest:
    """What POST /runs asks for (api/schemas.py RunIn, its fields' documentation)."""

    plan: str | dict[str, Any]  # a stored plan's name, or a plan body {"name", "steps"}
    stops: list[int] | None = None
    bench_id: int | None = None
    vehicle_id: int | None = None
    variant: str = "d"
    period_s: float = 0.001
    blending: dict[str, Any] = field(default_factory=dict)
    clock: Clock | None = None
    pace: Pace = "realtime"
    seed: int = 0
    twin_truth: str | None = None
    twin_set: dict[str, float] = field(default_factory=dict)
    dry_run: bool = False


def new_run(s: Session, request: RunRequest, operator: str, runs: RunManager) -> Run:
    """The run the request describes, added to the session (FieldError if it cannot be)."""
    try:  # the brake model checks its thresholds' order
        with_blending(request.blending)
    except ParameterError as exc:
        raise _refused(exc, "blending.") from None
    plan, version = _plan(s, request)
    bench = _bench(s, request)
    if request.clock == "lockstep" and not bench.twin:
        raise FieldError("clock", "a hardware bench keeps its own clock: realtime")
    clock = request.clock or ("lockstep" if bench.twin else "realtime")
    twin = _twin_truth(request, bench.twin and (request.dry_run or clock == "lockstep"))
    vehicle = _vehicle(s, request)
    run = Run(
        kind="dry_run" if request.dry_run else "bench",
        bench_id=bench.id,
        vehicle_id=vehicle.id,
        plan_name=plan.name,
        plan=plan_body(plan),
        roads="," + ",".join(sorted({stop.road.kind for stop in plan.stops})) + ",",
        settings={
            "variant": request.variant,
            "period_s": request.period_s,
            "link_timeout_s": bench.link_timeout_s,  # the bench's, at creation
            "blending": request.blending,
            "axle": bench.axle,
            "clock": clock,
            "pace": request.pace,
            "seed": _seed(request),
            "twin": None if twin is None else twin.as_json(),
            "plan_version": version,  # of the stored plan it runs; None: a plan given inline
        },
        operator=operator,
        steps_total=len(plan.steps),
    )
    run.settings = run.settings | {"step_estimates_s": _estimates(run, plan, bench, vehicle, runs)}
    s.add(run)
    s.flush()
    return run


def dry_run_of(s: Session, source: Run, operator: str) -> Run:
    """A new dry run of `source`'s configuration (the twin's model, unpaced), added."""
    copy = Run(
        kind="dry_run",
        bench_id=source.bench_id,
        vehicle_id=source.vehicle_id,
        plan_name=source.plan_name,
        plan=source.plan,
        roads=source.roads,
        settings=source.settings,
        operator=operator,
        steps_total=source.steps_total,
    )
    s.add(copy)
    s.flush()
    return copy


def _plan(s: Session, request: RunRequest) -> tuple[Plan, int | None]:
    """The plan to run and, for a stored one, the version it is (its newest)."""
    version = None
    if isinstance(request.plan, str):
        row = s.scalar(select(PlanRow).where(PlanRow.name == request.plan))
        if row is None:
            raise FieldError("plan", f"no stored plan is called {request.plan!r}")
        plan, version = parse_plan(row.body, row.name), newest_version(s, row.id)
    else:
        try:
            plan = parse_plan(request.plan, str(request.plan.get("name", "")))
        except PlanError as exc:
            raise FieldError(f"plan.{exc.field}", exc.reason) from None
    if request.stops:
        try:
            plan = select_stops(plan, request.stops)
        except PlanError as exc:
            raise FieldError(exc.field, exc.reason) from None
    return plan, version


def _bench(s: Session, request: RunRequest) -> BenchRow:
    if request.bench_id is None:
        bench = s.scalar(select(BenchRow).order_by(BenchRow.id).limit(1))
    else:
        bench = s.get(BenchRow, request.bench_id)
    if bench is None and request.bench_id is None:
        raise FieldError("bench_id", "no bench is registered yet: start a bench agent")
    if bench is None:
        raise FieldError("bench_id", f"no bench has id {request.bench_id}")
    return bench


def _vehicle(s: Session, request: RunRequest) -> VehicleVersion:
    if request.vehicle_id is None:
        vehicle = s.scalar(select(VehicleVersion).order_by(VehicleVersion.id.desc()).limit(1))
    else:
        vehicle = s.get(VehicleVersion, request.vehicle_id)
    if vehicle is None:
        raise FieldError("vehicle_id", f"no vehicle version has id {request.vehicle_id}")
    return vehicle


def _estimates(
    run: Run, plan: Plan, bench: BenchRow, vehicle: VehicleVersion, runs: RunManager
) -> list[float]:
    """The run held to the service's caps, its loop settings built once; the plan's step
    estimates, kept with the run for its progress."""
    try:
        check_caps(plan, runs.caps)
    except CapError as exc:
        raise FieldError(exc.field, exc.reason) from None
    try:
        settings = run_settings(run, bench, vehicle)
    except ParameterError as exc:
        raise _refused(exc) from None
    return runs.pool.estimates(plan, settings)  # in the compute process: the GIL stays free


def _twin_truth(request: RunRequest, settable: bool) -> TwinTruth | None:
    """The twin's truth for the run: where the run sets it (lockstep, a dry run), the
    request's; None where the bench's hardware is its own (a real bench, the twin on its own
    clock)."""
    if not settable:
        if request.twin_truth is not None or request.twin_set:
            raise FieldError(
                "twin_set",
                "only a lockstep run or a dry run sets the twin's truth: a hardware bench, and "
                "the twin on its own clock, keep theirs",
            )
        return None
    try:
        changes, _ = split_seed(request.twin_set)  # the seed itself: run_seed
        return truth_of(request.twin_truth or "default", changes)
    except ParameterError as exc:
        raise FieldError(f"twin_set.{exc.field.removeprefix('twin.')}", _expected(exc)) from None


def _seed(request: RunRequest) -> int:
    """The twin's noise seed: `seed`, or `twin_set.seed` (refused when both differ)."""
    try:
        return run_seed(request.seed, split_seed(request.twin_set)[1])
    except ParameterError as exc:
        raise FieldError("twin_set.seed", _expected(exc)) from None


def _refused(exc: ParameterError, prefix: str = "") -> FieldError:
    return FieldError(prefix + exc.field, _expected(exc))


def _expected(exc: ParameterError) -> str:
    return f"expected {exc.expected}, got {exc.got!r}"
