"""Kill -9 a worker mid spin-up and watch the bus for the bench's safe torque off: the
real-time test of the twin's watchdog and its `make bench` figure share this one probe."""

from __future__ import annotations

import os
import signal
import time

import can

from trackbench.bench.protocol import Protocol
from trackbench.worker.run import BenchRun

SAFE_TORQUE_OFF = 3  # BENCH_STATUS.BenchState (bench/trackbench.dbc)


def kill_mid_spin_up(
    observer: can.BusABC, run: BenchRun, after_s: float = 1.5, timeout_s: float = 30.0
) -> tuple[float | None, float | None]:
    """SIGKILL the run's worker at its first MOTOR_CMD `after_s` in; (its last command, the
    bench's first safe-torque-off status), in perf_counter seconds, None where not seen."""
    protocol = Protocol()
    start = time.perf_counter()
    last = tripped = None
    try:
        while time.perf_counter() - start < timeout_s and tripped is None:
            msg = observer.recv(0.01)
            if msg is None:
                continue
            frame, now = protocol.decode(msg), time.perf_counter()
            if frame.name == "MOTOR_CMD" and last is None and now - start > after_s:
                os.kill(run.process.pid, signal.SIGKILL)
                last = now
            elif last is not None and frame.name == "BENCH_STATUS":
                tripped = now if frame.signals["BenchState"] == SAFE_TORQUE_OFF else None
    finally:
        run.process.join(5)
    return last, tripped
