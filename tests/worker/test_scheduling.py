"""What a bench loop's process asks the OS for (pacing.py scheduling_for): SCHED_FIFO on the
realtime clock, the normal scheduler at nice −10 with the shortest slice in lockstep. Each case
runs in a process of its own: the scheduler is the process's, and this one's must not change."""

from __future__ import annotations

import multiprocessing
import os
import platform

import pytest

from trackbench.pacing import LOCKSTEP_NICE, normal_scheduling, scheduling_for
from trackbench.sched_slice import SLICE_MIN_NS, slice_ns

KERNEL = tuple(int(part) for part in platform.release().split(".")[:2])


def _ask(clock: str, out: multiprocessing.Queue) -> None:  # type: ignore[type-arg]
    granted = scheduling_for(clock, 20)  # type: ignore[arg-type]
    out.put((granted, os.sched_getscheduler(0), os.getpriority(os.PRIO_PROCESS, 0), slice_ns()))


def _ask_then_normal(clock: str, out: multiprocessing.Queue) -> None:  # type: ignore[type-arg]
    """A process on a loop's scheduling that then asks for the service's (`trackbench serve`)."""
    scheduling_for(clock, 20)  # type: ignore[arg-type]
    normal_scheduling()
    out.put(("normal", os.sched_getscheduler(0), os.getpriority(os.PRIO_PROCESS, 0), slice_ns()))


def _granted(clock: str, ask=_ask) -> tuple[str, int, int, int | None]:  # type: ignore[no-untyped-def]
    out: multiprocessing.Queue = multiprocessing.Queue()  # type: ignore[type-arg]
    process = multiprocessing.get_context("fork").Process(target=ask, args=(clock, out))
    process.start()
    process.join(10)
    return out.get(timeout=10)  # type: ignore[no-any-return]


def test_a_lockstep_loop_keeps_the_normal_scheduler_at_a_raised_weight_and_a_short_slice():
    granted, policy, nice, slice_ = _granted("lockstep")
    assert policy == os.SCHED_OTHER
    weight, *slices = granted.split(",")
    if weight == "normal":  # an ordinary user may not raise its weight
        assert nice >= 0
    else:
        assert (weight, nice) == (f"nice:{LOCKSTEP_NICE}", LOCKSTEP_NICE)
    if KERNEL >= (6, 12):  # EEVDF's custom slices
        assert (slices, slice_) == ([f"slice:{SLICE_MIN_NS // 1000}us"], SLICE_MIN_NS)
    else:
        assert slices == []


def test_a_realtime_loop_asks_for_fifo():
    granted, policy, _, _ = _granted("realtime")
    if granted == "normal":
        pytest.skip("this user may not use SCHED_FIFO (no CAP_SYS_NICE / rtprio)")
    assert (granted, policy) == ("fifo:20", os.SCHED_FIFO)


@pytest.mark.parametrize("clock", ["realtime", "lockstep"])
def test_the_service_drops_an_inherited_real_time_or_raised_scheduling(clock):
    _, policy, nice, slice_ = _granted(clock, _ask_then_normal)
    assert (policy, nice) == (os.SCHED_OTHER, 0)
    assert slice_ is None or slice_ > SLICE_MIN_NS  # the kernel's own slice again
