"""The bench over CAN (issue 4): loop timing, E on Table 3, safety deadlines, dry run, bus load."""

from __future__ import annotations

import os
import signal
import time
from collections.abc import Iterator

import numpy as np

from benchmarks.report import Figure, host_steal_s
from trackbench.analysis.error import relative_error
from trackbench.analysis.stops import analyse_run, simulated_reference
from trackbench.bench.bus import open_bus
from trackbench.bench.embedded import embedded_twin
from trackbench.bench.protocol import Protocol
from trackbench.worker.loop import LoopSettings
from trackbench.worker.plan import paper_plan, parse_plan
from trackbench.worker.recorder import COLUMN
from trackbench.worker.run import BenchRun, RunResult, dry_run

STALL_S = 0.005  # five periods without a sample: the process was not run (docs/bench.md)

SHORT = parse_plan(
    {
        "name": "short",
        "steps": [
            {"kind": "spin_up", "speed_rpm": 600, "settle_s": 0.2},
            {"kind": "brake", "pressure_mpa": 1.0},
        ],
    }
)


def paper_over_can() -> Iterator[Figure]:
    """The `paper` plan at 1 kHz against the twin process: timing, E on the nine cells, the bus."""
    settings = LoopSettings()
    steal_before = host_steal_s()
    with embedded_twin(settings.axle) as config:
        result = BenchRun(paper_plan(), settings, config).collect()
    steal_after = host_steal_s()
    steal = (
        f"; the host stole {1e3 * (steal_after - steal_before):.0f} ms of CPU meanwhile"
        if steal_before is not None and steal_after is not None
        else ""
    )
    gaps = np.diff(result.data[:, COLUMN["t_s"]]) if len(result.data) else np.zeros(0)
    stalls = int(np.count_nonzero(gaps > STALL_S))
    pacing = result.pacing
    assert pacing is not None
    safe = next((e for e in result.events if e.kind == "safe_state"), None)
    ended = "completed" if result.outcome == "completed" else f"ABORTED: {safe and safe.detail}"
    yield Figure(
        "paper plan over CAN: period error p99",
        pacing.period_error_p99_us,
        "µs",
        200,
        note=f"{pacing.periods} periods, p50 {pacing.period_p50_us:g} µs; run {ended}",
    )
    misses = 100.0 * pacing.deadline_misses / max(pacing.periods, 1)
    yield Figure(
        "paper plan over CAN: deadline misses",
        misses,
        "%",
        0.1,
        note=f"{pacing.deadline_misses} of {pacing.periods}; {stalls} stalls over"
        f" {STALL_S * 1e3:g} ms between samples{steal}",
    )
    yield Figure(
        "bus load measured (DBC worst case 47 %)",
        100 * (result.bus_load or 0),
        "%",
        60,
        note=f"{result.frames_per_s:.0f} frames/s",
    )
    stops = analyse_run(result.data, result.stops, settings)
    for channel in ("left_torque", "right_torque", "speed"):
        worst = max((s.e_max[channel] or float("inf")) for s in stops) if stops else float("inf")
        cells = " ".join(
            f"{s.road[:3]}{s.pressure_mpa:g}:"
            + (f"{s.e_max[channel] * 100:.2f}" if s.e_max[channel] is not None else "-")
            for s in stops
        )
        yield Figure(
            f"Table 3 E_max {channel}, worst of {len(stops)} stops",
            100 * worst,
            "%",
            1.0,
            note=cells,
        )


def link_loss() -> Figure:
    """Twin silent mid-run: the age of the last bench frame when the loop went safe."""
    settings = LoopSettings()
    with embedded_twin(settings.axle, "--fault", "kind=silence,at=1.0") as config:
        result = BenchRun(SHORT, settings, config).collect()
    lost = [e for e in result.events if e.cause == "link_lost" and e.value is not None]
    age_ms = 1e3 * lost[0].value if lost and lost[0].value is not None else float("inf")
    return Figure("bench frames lost → safe state commanded", age_ms, "ms", 20)


def worker_killed() -> Figure:
    """Kill -9 the worker mid spin-up: time from its last command to the twin's safe torque off."""
    protocol = Protocol()
    with embedded_twin("rigid") as config:
        observer = open_bus(config)
        run = BenchRun(SHORT, LoopSettings(), config)
        last = tripped = None
        start = time.perf_counter()
        killed = False
        try:
            while time.perf_counter() - start < 20 and tripped is None:
                msg = observer.recv(0.01)
                if msg is None:
                    continue
                frame, now = protocol.decode(msg), time.perf_counter()
                if frame.name == "MOTOR_CMD" and not killed:
                    last = now
                    if now - start > 1.5:
                        os.kill(run.process.pid, signal.SIGKILL)
                        killed = True
                elif killed and frame.name == "BENCH_STATUS" and frame.signals["BenchState"] == 3:
                    tripped = now
        finally:
            observer.shutdown()
            run.process.join(5)
    latency = (tripped - last) * 1e3 if tripped and last else float("inf")
    return Figure(
        "worker killed → twin removes motor torque",
        latency,
        "ms",
        50,
        note="the twin reports safe torque off at once; the observer adds the link",
    )


def dry_run_speed() -> Iterator[Figure]:
    result = dry_run(paper_plan())
    ratio = result.duration_s / result.wall_s
    yield Figure(
        "dry run of the paper plan, faster than real time",
        ratio,
        "×",
        50,
        better="higher",
        note=f"{result.duration_s:.0f} s in {result.wall_s:.1f} s",
    )
    yield e_noise_floor(result)


def e_noise_floor(result: RunResult, draws: int = 30) -> Figure:
    """Torque E_max of a perfect bench: the paper stops' references against themselves, each
    side measured by its own torque meter with the twin's noise (two independent draws added to
    the reference, whose own noise then cancels) and nothing else wrong. The worst of the 18
    torque cells is what the meters' noise alone costs the Table 3 target."""
    settings, rng = LoopSettings(), np.random.default_rng(0)
    noise_nm = settings.bench.sensors.torque_noise_nm
    references = [simulated_reference(result.data, w, settings) for w in result.stops]
    worst = [
        max(
            relative_error(*(torque + rng.normal(0.0, noise_nm, (2, len(torque)))), 1e3).e_max
            for ref in references
            for torque in (ref.brake_torque_nm_left, ref.brake_torque_nm_right)
        )
        for _ in range(draws)
    ]
    return Figure(
        "Table 3 torque E_max of a perfect bench (meter noise)",
        100 * float(np.median(worst)),
        "%",
        1.0,
        note=f"worst of 18 cells, median of {draws} draws, max {100 * max(worst):.2f} %,"
        f" over 1 % in {sum(w > 0.01 for w in worst)}: the floor under the E figures below",
    )


def figures() -> Iterator[Figure]:
    yield from dry_run_speed()
    yield link_loss()
    yield worker_killed()
    yield from paper_over_can()
