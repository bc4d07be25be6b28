"""Limits and alarms, in the manner of NI VeriStand's alarms: a level and a delay.

Each `Limit` watches one channel of both sides against a warning and a critical level; a level
counts only once the channel has stayed beyond it for the limit's delay (a spike shorter than the
delay is no alarm), and it clears as soon as the channel is back. A critical alarm makes the
worker go to its safe state. `AlarmMonitor.check` runs every period on floats and returns the
alarms that changed, which the worker records as events.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

from trackbench.loadsim.plant import Bench
from trackbench.physics.brakes import RPM_PER_RAD_S
from trackbench.physics.validation import ParameterError

OK, WARNING, CRITICAL = 0, 1, 2
# assumption: a limit that waits longer than this protects nothing at 1500 rpm (25 turns)
MAX_DELAY_S = 1.0
NEVER = float("-inf")  # not beyond the level
LEVEL_NAMES = ("ok", "warning", "critical")


@dataclass(frozen=True)
class Limit:
    """`channel` beyond `warning` / `critical` for `delay_s` raises that level (upper limits)."""

    name: str
    channel: str  # a Measurements field prefix: "{channel}_left" and "{channel}_right"
    warning: float
    critical: float
    delay_s: float
    unit: str
    rating: float = math.inf  # what the bench's hardware is rated for: critical stays below

    def __post_init__(self) -> None:
        if not self.warning < self.critical:
            raise ParameterError(
                f"{self.name}.warning", f"below critical ({self.critical})", self.warning
            )
        if not self.critical <= self.rating:
            raise ParameterError(
                f"{self.name}.critical",
                f"at most the bench's rating, {self.rating:g} {self.unit}",
                self.critical,
            )
        if not 0 <= self.delay_s <= MAX_DELAY_S:
            raise ParameterError(
                f"{self.name}.delay_s", f"a delay in [0, {MAX_DELAY_S:g}] s", self.delay_s
            )


def default_limits(bench: Bench) -> tuple[Limit, ...]:
    """The bench's limits (assumptions, each against what it protects)."""
    meter = bench.sensors.torque_full_scale_nm
    drive = bench.motor.torque_limit_nm
    top_rpm = bench.motor.speed_limit_rad_s * RPM_PER_RAD_S
    return (
        # the plans run at 1500 rpm; the loading motor is rated to 3000 rpm
        Limit("overspeed", "speed_rpm", 1700.0, 1900.0, 0.05, "rpm", rating=top_rpm),
        # the brake torque meters clip at their full scale
        Limit(
            "brake_over_torque",
            "brake_torque_nm",
            0.9 * meter,
            0.98 * meter,
            0.02,
            "N·m",
            rating=meter,
        ),
        # organic pads fade above ~450 °C, discs crack above ~600 °C (rating: assumption, the
        # grey-iron disc's limit)
        Limit("disc_over_temperature", "disc_temp_c", 450.0, 600.0, 0.5, "°C", rating=700.0),
        # the drive limits its command to its rating (spin-up runs there by design): feedback
        # beyond it means the drive or its torque measurement has failed; rating: assumption,
        # a drive's 20 % short overload
        Limit(
            "motor_over_torque",
            "motor_torque_abs_nm",
            1.03 * drive,
            1.1 * drive,
            0.05,
            "N·m",
            rating=1.2 * drive,
        ),
    )


LIMIT_FIELDS = ("warning", "critical", "delay_s")


def with_overrides(limits: tuple[Limit, ...], overrides: dict[str, Any]) -> tuple[Limit, ...]:
    """`limits` with {name: {warning, critical, delay_s}} applied; ParameterError names the
    field ("overspeed.critical") when a name, key or value is not acceptable."""
    by_name = {lim.name: lim for lim in limits}
    for name, changes in overrides.items():
        if name not in by_name:
            raise ParameterError(name, f"one of {', '.join(by_name)}", name)
        if not isinstance(changes, dict):
            raise ParameterError(name, "an object of warning, critical, delay_s", changes)
        for key, value in changes.items():
            ok = isinstance(value, int | float) and not isinstance(value, bool)
            if key not in LIMIT_FIELDS:
                raise ParameterError(f"{name}.{key}", f"one of {', '.join(LIMIT_FIELDS)}", key)
            if not (ok and math.isfinite(value)):
                raise ParameterError(f"{name}.{key}", "a finite number", value)
        values: dict[str, Any] = {k: float(v) for k, v in changes.items()}
        by_name[name] = dataclasses.replace(by_name[name], **values)
    return tuple(by_name.values())


@dataclass(frozen=True)
class AlarmChange:
    """An alarm that changed level: what, which side, the new level, the value that did it."""

    limit: Limit
    side: str
    level: int
    value: float

    def describe(self) -> str:
        lim = self.limit
        bound = lim.critical if self.level == CRITICAL else lim.warning
        if self.level == OK:
            return f"{lim.name} {self.side}: back to normal ({self.value:.1f} {lim.unit})"
        return (
            f"{lim.name} {self.side}: {LEVEL_NAMES[self.level]}, {self.value:.1f} {lim.unit} "
            f"beyond {bound:g} {lim.unit} for {lim.delay_s:g} s"
        )


def alarm_level(detail: str) -> tuple[str, str] | None:
    """(side, level name) of an alarm event's detail as `AlarmChange.describe` wrote it ("ok"
    for back to normal), or None for any other text: the store's alarm records rest on it."""
    head, _, rest = detail.partition(": ")
    _, _, side = head.rpartition(" ")
    if side not in ("left", "right"):
        return None
    if rest.startswith("back to normal"):
        return side, LEVEL_NAMES[OK]
    level = rest.partition(",")[0]
    return (side, level) if level in LEVEL_NAMES[WARNING:] else None


class _Watch:
    """One limit on one side: its level and since when the channel is beyond each level."""

    __slots__ = ("attribute", "level", "limit", "side", "since_critical", "since_warning")

    def __init__(self, limit: Limit, side: str) -> None:
        self.limit, self.side, self.attribute = limit, side, f"{limit.channel}_{side}"
        self.level = OK
        self.since_warning = self.since_critical = NEVER


class AlarmMonitor:
    """Levels of every limit on both sides; `check(now, source)` once per period."""

    def __init__(self, limits: tuple[Limit, ...]) -> None:
        self.limits = limits
        self._watches = [_Watch(lim, side) for lim in limits for side in ("left", "right")]
        self.worst = OK

    @property
    def level(self) -> dict[tuple[Limit, str], int]:
        return {(w.limit, w.side): w.level for w in self._watches}

    def check(self, now: float, source: object) -> list[AlarmChange]:
        """New levels after their delays, reading `{channel}_{side}` attributes of `source`."""
        changes: list[AlarmChange] = []
        worst = OK
        for w in self._watches:
            lim, value = w.limit, getattr(source, w.attribute)
            if value <= lim.warning and w.since_warning == NEVER:
                continue  # the usual period: below both levels (warning < critical), at OK
            if value > lim.warning:
                if w.since_warning == NEVER:
                    w.since_warning = now
            else:
                w.since_warning = NEVER
            if value > lim.critical:
                if w.since_critical == NEVER:
                    w.since_critical = now
            else:
                w.since_critical = NEVER
            level = OK
            if w.since_critical != NEVER and now - w.since_critical >= lim.delay_s:
                level = CRITICAL
            elif w.since_warning != NEVER and now - w.since_warning >= lim.delay_s:
                level = WARNING
            if level != w.level:
                w.level = level
                changes.append(AlarmChange(lim, w.side, level, value))
            worst = max(worst, level)
        self.worst = worst
        return changes


STUCK_S = 0.05  # assumption: 50 identical readings at 1 kHz; a live sensor's noise (0.1 rpm RMS
# over a 0.01 rpm step, 5 N·m over 0.3 N·m) changes its reading almost every sample


class StuckSensor:
    """A sensor whose reading has not changed for `STUCK_S` while it should be moving."""

    __slots__ = ("_last", "_since", "name")

    def __init__(self, name: str) -> None:
        self.name = name
        self._last = float("nan")
        self._since = NEVER

    def check(self, now: float, value: float, live: bool) -> bool:
        """True once `value` has stayed identical for STUCK_S while `live` (e.g. turning)."""
        if value != self._last or not live:
            self._last, self._since = value, now
            return False
        return now - self._since >= STUCK_S


# a period may start this share of itself late and still command the safe state within the link
# timeout, as the twin's watchdog allows (bench/twin.py WATCHDOG_JITTER_PERIODS). Measured: the
# loop's periods fall on the twin's (the tripping age read 19.000 ± 0.0001 ms, 5 runs): with the
# threshold at timeout − period the age sat on it, and a hair decided between 19 ms and 20.0x
LINK_JITTER_PERIODS = 0.5


def link_trip_age_s(period_s: float, timeout_s: float) -> float:
    """The age of the last bench frame past which the loop goes safe.

    The last period to command the safe state within `timeout_s` of that frame is the one whose
    age exceeds timeout − period; tripping at timeout − 1.5·period keeps a period that starts up
    to half a period late within it. The allowance shrinks to nothing at a timeout of three
    periods, so the threshold stays at two periods or more there: a fresh frame that arrives
    just after a period's start reads up to two periods old. A shorter timeout (two periods at
    the least, `LoopSettings`) trips on such a frame: the admin chose it, and it errs safe.
    """
    allowance = min(LINK_JITTER_PERIODS * period_s, max(0.0, timeout_s - 3 * period_s))
    return timeout_s - period_s - allowance
