"""What a run must satisfy to be created and to start: its settings, its bounds, the bench's.

At creation (the API's POST /runs) the plan is parsed, the loop's settings are built from the
run, its bench and its vehicle, the plan is held to the service's caps and its step estimates
are computed, so that a launch has nothing left to check but the bench: busy, e-stop latched, a
critical alarm unacknowledged, a sensor overdue for calibration, room on the disk for what the
run may record.
"""

from __future__ import annotations

import shutil
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from sqlalchemy.orm import Session

from trackbench.bench.truth import TwinTruth
from trackbench.contracts.channels import CHANNELS
from trackbench.contracts.plans import Plan
from trackbench.loadsim.plant import Bench
from trackbench.physics.brakes import with_blending
from trackbench.physics.contract import parse_vehicle
from trackbench.service import alarms
from trackbench.service.calibration import gains
from trackbench.service.monitor import BenchHandle, Latch
from trackbench.store.models import BenchRow, Run, VehicleVersion
from trackbench.worker.hold import HOLD_MAX_S
from trackbench.worker.loop import SAFE_STATE_MAX_S
from trackbench.worker.safety import default_limits, with_overrides
from trackbench.worker.settings import LINK_TIMEOUT_S, LoopSettings

# one stored sample: every channel as float64, plus ≈ 10 % for SQLite's pages and the WAL
# (measured: a 60 s run of 26 channels takes 13.7 MB in the file for 12.5 MB of samples)
BYTES_PER_SAMPLE = len(CHANNELS) * 8 * 1.1


@dataclass(frozen=True)
class Caps:
    """Bounds on what one request may make the service do (TRACKBENCH_* settings, an admin's)."""

    plan_s: float = 7200.0  # issue 12: 2 h of plan time (the steps' timeouts, their worst case)
    plan_steps: int = 300  # 100 stops with their spin-up and wait
    dry_runs: int = 2  # at a time, in all (each takes a core)
    dry_runs_per_user: int = 1


class CapError(ValueError):
    """A plan beyond the service's caps: `field` and a sentence with the bound."""

    def __init__(self, field: str, reason: str) -> None:
        self.field, self.reason = field, reason
        super().__init__(f"{field}: {reason}")


class BusyError(Exception):
    """The bench (or the service's dry-run capacity) is taken: a 409 with the sentence and
    `code`, the refusal's kind for clients that act on it (api/errors.py)."""

    code = "busy"


class LatchedError(BusyError):
    """The bench's e-stop is latched: no run until its reset."""

    code = "latched"


class AlarmError(BusyError):
    """The bench holds a critical alarm nobody has acknowledged (service/alarms.py)."""

    code = "alarm"


class HoldError(BusyError):
    """A hold or a resume that does not apply to the run as it is (worker/hold.py)."""

    code = "hold"


class CalibrationError(BusyError):
    """A sensor of the bench is overdue for calibration (service/calibration.py): an admin
    may launch anyway with a reason."""

    code = "calibration_overdue"


def plan_time_s(plan: Plan) -> float:
    """The longest a plan can run: every step to its timeout (the loop's own budget)."""
    return sum(step.timeout_s for step in plan.steps)


def check_caps(plan: Plan, caps: Caps) -> None:
    if len(plan.steps) > caps.plan_steps:
        raise CapError(
            "plan.steps",
            f"at most {caps.plan_steps} steps (the service's cap), got {len(plan.steps)}",
        )
    total = plan_time_s(plan)
    if total > caps.plan_s:
        raise CapError(
            "plan.steps",
            f"the steps' timeouts add up to {total:g} s; the service's cap on plan time is "
            f"{caps.plan_s:g} s",
        )


def record_bytes(plan: Plan, period_s: float) -> int:
    """What a run of `plan` may record at most: every step to its timeout, then the safe state."""
    return int((plan_time_s(plan) + SAFE_STATE_MAX_S) / period_s * BYTES_PER_SAMPLE)


def check_room(data_dir: Path, plan: Plan, period_s: float) -> None:
    """BusyError unless the data directory's disk has room for the run's worst case."""
    _check_free(data_dir, record_bytes(plan, period_s), "this plan", "shorten the plan's timeouts")


def check_hold_room(data_dir: Path, period_s: float) -> None:
    """BusyError unless the disk has room for the longest hold's record (worker/hold.py): the
    loop records at its full rate while held."""
    needed = int(HOLD_MAX_S / period_s * BYTES_PER_SAMPLE)
    _check_free(data_dir, needed, f"a hold of {HOLD_MAX_S:g} s", "abort the run instead")


def _check_free(data_dir: Path, needed: int, what: str, instead: str) -> None:
    free = shutil.disk_usage(data_dir).free
    if free < needed:
        raise BusyError(
            f"the data directory has {free / 1e6:.0f} MB free; {what} may record up to "
            f"{needed / 1e6:.0f} MB: free space, or {instead}"
        )


def bench_refusal(
    s: Session, bench_id: int, name: str, monitor: BenchHandle | None
) -> BusyError | None:
    """Why the bench may take no run now, busy or not (a launch, the queue's start, a resume):
    a critical alarm nobody has acknowledged, its e-stop latched, no link; None when it may.
    In that order: a critical limit both raises the alarm and latches the e-stop, and the alarm
    is acknowledged (what happened, said) before the latch is reset."""
    unseen = alarms.blocking(s, bench_id)
    if unseen is not None:
        return AlarmError(alarms.blocking_sentence(name, unseen))
    if monitor is not None and monitor.latch is not None:
        return LatchedError(latched_sentence(name, bench_id, monitor.latch))
    if monitor is not None and not monitor.status.connected:
        detail = monitor.status.detail
        return BusyError(f"no link to {name}" + (f": {detail}" if detail else ""))
    return None


def latched_sentence(name: str, bench_id: int, latch: Latch) -> str:
    return (
        f"bench {name}: its e-stop is latched ({latch.by}, {latch.since:%Y-%m-%d %H:%M:%S} UTC); "
        f"reset it with a reason first: POST /api/v1/benches/{bench_id}/estop/reset"
    )


def run_settings(run: Run, bench: BenchRow, vehicle: VehicleVersion) -> LoopSettings:
    """The loop's settings from the run, its bench and its vehicle (ParameterError naming the
    field when they do not make a loop: checked at creation)."""
    return loop_settings(launch_order(run, bench, vehicle))


def launch_order(run: Run, bench: BenchRow, vehicle: VehicleVersion) -> dict[str, Any]:
    """What a loop's settings are made of, as JSON: a bench agent makes the very same settings
    from it (`loop_settings`) on its own PC (issue 17)."""
    return {
        "settings": run.settings,
        "limits": bench.limits,
        "axle": bench.axle,
        "vehicle": vehicle.parameters,
    }


def loop_settings(order: dict[str, Any]) -> LoopSettings:
    settings: dict[str, Any] = order["settings"]
    rig = Bench()
    limits = with_overrides(default_limits(rig), order["limits"]) if order["limits"] else None
    return LoopSettings(
        vehicle=parse_vehicle(order["vehicle"]),
        bench=rig,
        variant=settings.get("variant", "d"),
        axle=order["axle"],
        period_s=float(settings.get("period_s", 0.001)),
        link_timeout_s=float(settings.get("link_timeout_s", LINK_TIMEOUT_S)),
        limits=limits,
        brakes=with_blending(settings.get("blending", {})),
        clock=settings.get("clock", "realtime"),  # runs made before the clocks: realtime
        pace=settings.get("pace", "realtime"),
        seed=int(settings.get("seed", 0)),
        twin=stored_truth(settings),
        calibration=tuple(
            (str(field), float(gain), float(offset))
            for field, gain, offset in gains(settings.get("calibration", {}))
        ),
    )


def stored_truth(settings: dict[str, Any]) -> TwinTruth:
    """The twin's truth a run was created with (its settings); runs made before the truth met
    a nominal twin, and a run whose bench is its own hardware (None) sends none."""
    if "twin" not in settings:
        return TwinTruth.nominal()
    stored = settings["twin"]
    return TwinTruth() if stored is None else TwinTruth().with_changes(stored)


def stored_estimates(run: Run) -> list[float] | None:
    value: Any = run.settings.get("step_estimates_s")
    return [float(v) for v in value] if isinstance(value, list) else None
