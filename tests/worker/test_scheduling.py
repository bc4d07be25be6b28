"""What a bench loop's process asks the OS for (pacing.py scheduling_for): SCHED_FIFO on the
realtime clock, the normal scheduler at nice −10 in lockstep. Each case runs in a process of its
own: the scheduler is the process's, and this one's must not change."""

from __future__ import annotations

import multiprocessing
import os

import pytest

from trackbench.pacing import LOCKSTEP_NICE, normal_scheduling, scheduling_for


def _ask(clock: str, out: multiprocessing.Queue) -> None:  # type: ignore[type-arg]
    granted = scheduling_for(clock, 20)  # type: ignore[arg-type]
    out.put((granted, os.sched_getscheduler(0), os.getpriority(os.PRIO_PROCESS, 0)))


def _ask_then_normal(clock: str, out: multiprocessing.Queue) -> None:  # type: ignore[type-arg]
    """A process on a loop's scheduling that then asks for the service's (`trackbench serve`)."""
    scheduling_for(clock, 20)  # type: ignore[arg-type]
    normal_scheduling()
    out.put(("normal", os.sched_getscheduler(0), os.getpriority(os.PRIO_PROCESS, 0)))


def _granted(clock: str, ask=_ask) -> tuple[str, int, int]:  # type: ignore[no-untyped-def]
    out: multiprocessing.Queue = multiprocessing.Queue()  # type: ignore[type-arg]
    process = multiprocessing.get_context("fork").Process(target=ask, args=(clock, out))
    process.start()
    process.join(10)
    return out.get(timeout=10)  # type: ignore[no-any-return]


def test_a_lockstep_loop_keeps_the_normal_scheduler_at_a_raised_weight():
    granted, policy, nice = _granted("lockstep")
    assert policy == os.SCHED_OTHER
    if granted == "normal":  # an ordinary user may not raise its weight
        assert nice >= 0
    else:
        assert (granted, nice) == (f"nice:{LOCKSTEP_NICE}", LOCKSTEP_NICE)


def test_a_realtime_loop_asks_for_fifo():
    granted, policy, _ = _granted("realtime")
    if granted == "normal":
        pytest.skip("this user may not use SCHED_FIFO (no CAP_SYS_NICE / rtprio)")
    assert (granted, policy) == ("fifo:20", os.SCHED_FIFO)


@pytest.mark.parametrize("clock", ["realtime", "lockstep"])
def test_the_service_drops_an_inherited_real_time_or_raised_scheduling(clock):
    _, policy, nice = _granted(clock, _ask_then_normal)
    assert (policy, nice) == (os.SCHED_OTHER, 0)
