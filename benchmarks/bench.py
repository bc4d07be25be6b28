"""The bench over CAN (issues 4, 11): both clocks, safety deadlines, the dry run, the E floor.

The paper plan runs REPEATS times in lockstep at max pace over CAN, every other run beside a
CPU hog: each must complete with the dry run's very samples. The realtime clock's figures
(period error, misses: what a real bench asks of the loop) come from one run on it, and the
safety deadlines, whose subject is the wall clock, from the twin on its own clock.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator

import numpy as np
from tests.watchdog import kill_mid_spin_up

from benchmarks.report import Figure, cpu_hog, host_steal_s
from trackbench.analysis.error import relative_error
from trackbench.analysis.reference import simulated_reference
from trackbench.bench.bus import open_bus
from trackbench.bench.embedded import embedded_twin
from trackbench.contracts.channels import BENCH_COLUMNS, COLUMN
from trackbench.worker.plan import paper_plan, parse_plan
from trackbench.worker.run import BenchRun, RunResult, dry_run
from trackbench.worker.settings import LoopSettings

STALL_S = 0.005  # five periods without a sample: the process was not run (docs/bench.md)
REPEATS = 10  # issue 11: the paper plan in lockstep completes 10 of 10 times
REALTIME = LoopSettings(clock="realtime")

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
    """The `paper` plan at 1 kHz on the realtime clock, against the twin on its own clock (a real
    bench's conditions): loop timing and the bus."""
    settings = REALTIME
    steal_before = host_steal_s()
    with embedded_twin(settings.axle, "--clock", "realtime") as config:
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
        "paper plan, realtime clock: period error p99",
        pacing.period_error_p99_us,
        "µs",
        200,
        note=f"{pacing.periods} periods, p50 {pacing.period_p50_us:g} µs; run {ended}",
    )
    misses = 100.0 * pacing.deadline_misses / max(pacing.periods, 1)
    yield Figure(
        "paper plan, realtime clock: deadline misses",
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


def lockstep_paper(dry: RunResult) -> Iterator[Figure]:
    """The paper plan in lockstep at max pace over CAN, REPEATS times, every other one beside a
    CPU hog: each completes, each gives the dry run's samples, how fast it goes."""
    settings = LoopSettings(pace="max")
    results: list[tuple[bool, RunResult]] = []
    with embedded_twin(settings.axle) as config:
        for k in range(REPEATS):
            hogged = k % 2 == 1
            with cpu_hog() if hogged else contextlib.nullcontext():
                results.append((hogged, BenchRun(paper_plan(), settings, config).collect()))
    completed = [r for _, r in results if r.outcome == "completed"]
    same = [r for r in completed if _same_samples(r, dry)]
    difference = max((_largest_difference(r, dry) for r in completed), default=float("inf"))
    yield Figure(
        "paper plan, lockstep at max pace over CAN: completed",
        len(completed),
        f"of {REPEATS}",
        REPEATS,
        better="higher",
        note=f"{REPEATS // 2} of them beside a CPU hog; outcomes "
        + ",".join(r.outcome[:4] for _, r in results),
    )
    yield Figure(
        "… runs whose samples are the dry run's, bit for bit",
        len(same),
        f"of {REPEATS}",
        REPEATS,
        better="higher",
        note="every channel but loop_us; so every Table 3 is the same",
    )
    yield Figure(
        "… largest difference from the dry run, any sample",
        difference,
        "",
        1e-9,
        note="bench channels; inf if a run did not complete",
    )
    for hogged in (False, True):
        ratios = [
            r.duration_s / r.pacing.elapsed_s
            for h, r in results
            if h == hogged and r.pacing is not None and r.outcome == "completed"
        ]
        stalls = [r.pacing.stalls for h, r in results if h == hogged and r.pacing is not None]
        yield Figure(
            "… faster than real time" + (", beside a CPU hog" if hogged else ""),
            float(np.median(ratios)) if ratios else 0.0,
            "×",
            2.0,
            better="higher",
            note=f"median of {len(ratios)}; the loop's wall time; longest stall "
            f"{1e3 * max((st.longest_s for st in stalls), default=0):.1f} ms",
        )


def _same_samples(a: RunResult, b: RunResult) -> bool:
    columns = list(BENCH_COLUMNS)
    return a.data.shape == b.data.shape and np.array_equal(
        a.data[:, columns], b.data[:, columns], equal_nan=True
    )


def _largest_difference(a: RunResult, b: RunResult) -> float:
    if a.data.shape != b.data.shape:
        return float("inf")
    columns = list(BENCH_COLUMNS)
    both = np.isfinite(a.data[:, columns]) & np.isfinite(b.data[:, columns])
    if not np.array_equal(both, np.isfinite(a.data[:, columns])):
        return float("inf")  # NaN in one and not the other
    return float(np.max(np.abs(a.data[:, columns][both] - b.data[:, columns][both]), initial=0))


def link_loss() -> Figure:
    """Twin silent mid-run (realtime clock): the age of the last bench frame when the loop went
    safe."""
    settings = REALTIME
    with embedded_twin(settings.axle, "--fault", "kind=silence,at=1.0") as config:
        result = BenchRun(SHORT, settings, config).collect()
    lost = [e for e in result.events if e.cause == "link_lost" and e.value is not None]
    age_ms = 1e3 * lost[0].value if lost and lost[0].value is not None else float("inf")
    return Figure("bench frames lost → safe state commanded", age_ms, "ms", 20)


def worker_killed() -> Figure:
    """Kill -9 the worker mid spin-up: time from its last command to the twin's safe torque off."""
    with embedded_twin("rigid", "--clock", "realtime") as config:
        observer = open_bus(config)
        try:
            last, tripped = kill_mid_spin_up(observer, BenchRun(SHORT, REALTIME, config), 1.5, 20)
        finally:
            observer.shutdown()
    latency = (tripped - last) * 1e3 if tripped and last else float("inf")
    return Figure(
        "worker killed → twin removes motor torque",
        latency,
        "ms",
        50,
        note="the twin reports safe torque off at once; the observer adds the link",
    )


def dry_run_speed(result: RunResult) -> Iterator[Figure]:
    ratio = result.duration_s / result.wall_s
    yield Figure(
        "dry run of the paper plan, faster than real time",
        ratio,
        "×",
        100,
        better="higher",
        note=f"{result.duration_s:.0f} s in {result.wall_s:.1f} s; every frame through the"
        " DBC's scaling",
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
        f" over 1 % in {sum(w > 0.01 for w in worst)}: the floor under the verdict suite's Table 3",
    )


def figures() -> Iterator[Figure]:
    dry = dry_run(paper_plan())
    yield from dry_run_speed(dry)
    yield link_loss()
    yield worker_killed()
    yield from lockstep_paper(dry)
    yield from paper_over_can()
