"""The fair scheduler's custom slice (EEVDF, Linux 6.12 and later): a task with a short slice,
on waking, preempts the task that is running instead of waiting out the rest of its slice.

A lockstep loop sleeps to each period's time and must then run at once beside the service's
live work. Measured on these machines (kernel 6.18; a 1 kHz loop at nice −10 doing 150 µs of
work a period beside two CPU hogs; 5000 periods, twice): wake-ups late by p99 75–810 µs, at most
4.0–4.1 ms, 13–43 of them over 1 ms with the default slice; p99 60 µs, at most 0.45–1.3 ms, 0–1
over 1 ms with a 100 µs slice.
"""

from __future__ import annotations

import ctypes
import os
import platform

SLICE_MIN_NS = 100_000  # the shortest slice the kernel grants (it clamps to 0.1–100 ms)
# (sched_setattr, sched_getattr): arch/x86/entry/syscalls/syscall_64.tbl and
# include/uapi/asm-generic/unistd.h (arm64)
SYSCALLS = {"x86_64": (314, 315), "aarch64": (274, 275)}


class _Attr(ctypes.Structure):
    """struct sched_attr, include/uapi/linux/sched/types.h (SCHED_ATTR_SIZE_VER1, 56 bytes)."""

    _fields_ = (
        ("size", ctypes.c_uint32),
        ("sched_policy", ctypes.c_uint32),
        ("sched_flags", ctypes.c_uint64),
        ("sched_nice", ctypes.c_int32),
        ("sched_priority", ctypes.c_uint32),
        ("sched_runtime", ctypes.c_uint64),  # SCHED_OTHER: the slice asked for, in ns
        ("sched_deadline", ctypes.c_uint64),
        ("sched_period", ctypes.c_uint64),
        ("sched_util_min", ctypes.c_uint32),
        ("sched_util_max", ctypes.c_uint32),
    )


def _syscall(index: int, *args: object) -> bool:
    numbers = SYSCALLS.get(platform.machine())
    if numbers is None:
        return False
    libc = ctypes.CDLL(None, use_errno=True)
    return int(libc.syscall(numbers[index], *args)) == 0


def set_slice(requested_ns: int) -> bool:
    """This process on the normal scheduler at its nice with a slice of `requested_ns` (0: the
    kernel's own); False unless the kernel then reports that slice (one before 6.12 ignores the
    request) or where the architecture's call is unknown."""
    attr = _Attr(
        size=ctypes.sizeof(_Attr),
        sched_policy=os.SCHED_OTHER,
        sched_nice=os.getpriority(os.PRIO_PROCESS, 0),
        sched_runtime=requested_ns,
    )
    done = _syscall(0, 0, ctypes.byref(attr), 0)
    return done and (requested_ns == 0 or slice_ns() == requested_ns)


def slice_ns() -> int | None:
    """This process's slice as the kernel reports it; None where it does not."""
    attr = _Attr()
    if not _syscall(1, 0, ctypes.byref(attr), ctypes.sizeof(_Attr), 0):
        return None
    return int(attr.sched_runtime)
