"""Alarms: a level counts after its delay, clears at once, critical is reported as such; the
link watchdog's threshold commands the safe state within the timeout."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest

from trackbench.physics.validation import ParameterError
from trackbench.worker.safety import (
    CRITICAL,
    OK,
    WARNING,
    AlarmChange,
    AlarmMonitor,
    Limit,
    alarm_level,
    link_trip_age_s,
)

LIMIT = Limit("overspeed", "speed_rpm", 1700.0, 1900.0, 0.05, "rpm")


@dataclass
class Values:
    speed_rpm_left: float = 1500.0
    speed_rpm_right: float = 1500.0


def run(monitor: AlarmMonitor, values: Values, start: float, seconds: float, dt: float = 0.001):
    changes = []
    for k in range(round(seconds / dt)):
        changes += [(start + k * dt, c) for c in monitor.check(start + k * dt, values)]
    return changes


def test_a_level_counts_only_after_its_delay():
    monitor = AlarmMonitor((LIMIT,))
    changes = run(monitor, Values(speed_rpm_left=1800.0), 0.0, 0.2)
    assert len(changes) == 1
    t, change = changes[0]
    assert change.level == WARNING and change.side == "left"
    assert t == pytest.approx(0.05, abs=0.0015)
    assert "1800.0 rpm beyond 1700 rpm for 0.05 s" in change.describe()


def test_a_spike_shorter_than_the_delay_is_no_alarm():
    monitor = AlarmMonitor((LIMIT,))
    assert run(monitor, Values(speed_rpm_right=2500.0), 0.0, 0.03) == []
    assert run(monitor, Values(), 0.03, 0.2) == []


def test_critical_after_its_delay_and_back_to_normal_at_once():
    monitor = AlarmMonitor((LIMIT,))
    changes = run(monitor, Values(speed_rpm_left=2000.0), 0.0, 0.1)
    assert [c.level for _, c in changes] == [CRITICAL]
    assert monitor.worst == CRITICAL
    back = run(monitor, Values(), 0.1, 0.01)
    assert [c.level for _, c in back] == [OK] and monitor.worst == OK


def test_limit_levels_are_validated():
    with pytest.raises(ParameterError, match="warning"):
        Limit("x", "speed_rpm", 2000.0, 1000.0, 0.1, "rpm")


def test_an_alarm_events_detail_reads_back_as_its_side_and_level():
    """The store's alarm records rest on alarm_level reading what describe() wrote."""
    for level, name in ((WARNING, "warning"), (CRITICAL, "critical"), (OK, "ok")):
        for side in ("left", "right"):
            change = AlarmChange(LIMIT, side, level, 1800.0)
            assert alarm_level(change.describe()) == (side, name)
    assert alarm_level("overspeed left: something else") is None
    assert alarm_level("no bench measurement for 30 ms") is None


def first_tripping_age_s(threshold_s, phase_s, late_s, period_s=0.001):
    """The frame age the loop reads when it trips: its periods start `phase_s` after the last
    frame and every `period_s`, the one that trips `late_s` late."""
    k = np.floor((threshold_s - phase_s) / period_s) + 1  # the first on-time age above it
    return phase_s + k * period_s + late_s


@pytest.mark.parametrize("late_periods", [0.0, 0.2, 0.45])
def test_lost_frames_trip_within_the_timeout_at_any_phase_even_from_a_late_period(late_periods):
    """The safe state is commanded within 20 ms of the last frame however the loop's periods
    fall against it, also when the tripping period started up to half a period late."""
    period, timeout = 0.001, 0.020
    threshold = link_trip_age_s(period, timeout)
    ages = [
        first_tripping_age_s(threshold, phase, late_periods * period)
        for phase in np.linspace(0.0, period, 101)[:-1]
    ]
    assert max(ages) <= timeout - period / 2 + late_periods * period + 1e-12
    assert max(ages) <= timeout
    assert min(ages) > threshold


def test_the_link_threshold_never_falls_below_two_periods_until_the_timeout_does():
    """A fresh frame arriving just after a period's start reads up to two periods old: no
    timeout of three periods or more may trip on it; at two periods the threshold is one."""
    for period in (1e-4, 1e-3, 1e-2):
        assert link_trip_age_s(period, 20 * period) == pytest.approx(18.5 * period)
        assert link_trip_age_s(period, 3.2 * period) == pytest.approx(2 * period)
        assert link_trip_age_s(period, 3 * period) == pytest.approx(2 * period)
        assert link_trip_age_s(period, 2 * period) == pytest.approx(period)
        timeouts = np.linspace(3 * period, 50 * period, 200)
        thresholds = [link_trip_age_s(period, t) for t in timeouts]
        assert min(thresholds) >= 2 * period - 1e-15
        assert all(np.diff(thresholds) >= -1e-15)  # a longer timeout never trips sooner
