"""The transfer torque (issue 14): the hard axle's controller on its estimated shaft.

Dry runs of the paper's stops against the twin as built (its shaft k ×0.9, ζ ×1.2 of the
datasheet's) and against twins whose shaft is half or twice as stiff, over SEEDS noise seeds,
the loop on the shaft its first spin-up identified (what it found is in the notes):
the chamber torque against T_d in N·m at 1 and 2 MPa, its E at 3 MPa twice — against the
reference vehicle (the verdict's channel: the brakes' own truth is in it) and against the
emulated vehicle's own T_d (the controller's share). Then the shaft's closed-loop damping,
from the overshoot of its torque after a step in T_d on the two-spindle plant, shafts ×0.5…×2
and ζ 0.1…0.5.
"""

from __future__ import annotations

import math
import statistics
from collections.abc import Iterator

import numpy as np

from benchmarks.report import Figure
from trackbench.analysis.stop_result import StopResult
from trackbench.analysis.stops import analyse_run
from trackbench.bench.truth import TwinTruth
from trackbench.loadsim import Axle, AxleBench, AxleLoop, Bench, Sensors
from trackbench.loadsim.axle_loop import SHAFT_MODEL
from trackbench.loadsim.shaft_identification import identify_offline
from trackbench.physics import TABLE2_ROADS, Vehicle
from trackbench.worker.plan import paper_plan, select_stops
from trackbench.worker.run import dry_run
from trackbench.worker.settings import LoopSettings

SEEDS = 20  # issue 14: robustness over ≥ 20 seeds
STIFFNESS = (0.5, 1.0, 2.0)  # × the loop's model of the shaft
DAMPING_RATIOS = (0.1, 0.3, 0.5)  # issue 14: ζ 0.1–0.5
STEP_NM = 200.0  # the step in T_d/i_r: 400 N·m more brake on the right


def stops(numbers: tuple[int, ...], seed: int, **changes: float) -> tuple[list[StopResult], float]:
    """The stops' results, and the stiffness the run's spin-up identified (N·m/rad)."""
    settings = LoopSettings(seed=seed, twin=TwinTruth().with_changes(changes))
    result = dry_run(select_stops(paper_plan(), list(numbers)), settings)
    (found,) = [e.value for e in result.events if e.kind == "identified"]
    assert found is not None
    return analyse_run(result.data, result.stops, settings, lag_s=result.link_lag_s), found


def chamber_rms() -> Iterator[Figure]:
    """The chamber torque's RMS difference from the reference's T_d, worst of the three roads."""
    for pressure, numbers, target in ((1, (1, 4, 7), 3.0), (2, (2, 5, 8), 5.0)):
        results, _ = stops(numbers, 0)
        rms = [s.channels["chamber_torque"].difference_rms or math.inf for s in results]
        yield Figure(
            f"chamber torque − T_d at {pressure} MPa, RMS, worst road",
            max(rms),
            "N·m",
            target,
            note="roads " + " / ".join(f"{x:.2f}" for x in rms) + " (12–13 N·m before issue 14)",
        )


# the twins' shafts: as built (k ×0.9, ζ ×1.2 of the datasheet's), k ×0.5 and ×2 (issue 14's
# targets), and damped at ζ 0.1 and 0.5 (its robustness range; the datasheet's ζ is 0.3)
SHAFTS: dict[str, dict[str, float]] = {
    "as built": {},
    "k ×0.5": {"shaft_stiffness_scale": 0.5},
    "k ×2": {"shaft_stiffness_scale": 2.0},
    "ζ 0.1": {"shaft_damping_scale": 0.1 / 0.3},
    "ζ 0.5": {"shaft_damping_scale": 0.5 / 0.3},
}


def chamber_e() -> Iterator[Figure]:
    """E at 3 MPa over SEEDS seeds, the 3 MPa stop on the horizontal road, per shaft."""
    for label, changes in SHAFTS.items():
        equivalence, fidelity, rms, found = [], [], [], []
        for seed in range(SEEDS):
            (s,), k = stops((3,), seed, **changes)
            found.append(k)
            equivalence.append(s.e_max["chamber_torque"] or math.inf)
            assert s.fidelity is not None
            fidelity.append(s.fidelity.chamber_e_max or math.inf)
            rms.append(s.fidelity.chamber_rms_nm or math.inf)
        yield Figure(
            f"3 MPa chamber E against the vehicle's T_d, {label}, worst",
            100 * max(fidelity),
            "%",
            5.0,
            note=f"median {100 * statistics.median(fidelity):.1f} % of {SEEDS} seeds; RMS "
            f"median {statistics.median(rms):.1f}, worst {max(rms):.1f} N·m; against the "
            f"reference (brakes' truth included) median {100 * statistics.median(equivalence):.1f}"
            f" %, worst {100 * max(equivalence):.1f} %; k identified {min(found) / 1e3:.1f}–"
            f"{max(found) / 1e3:.1f} kN·m/rad",
        )


def step_overshoot(stiffness_scale: float, damping_ratio: float) -> float:
    """The shaft torque's overshoot after a step in T_d (a fraction of the step), on the
    two-spindle plant without noise, the loop on the shaft it identified there first."""
    quiet = Bench(sensors=Sensors.ideal())
    axle = Axle(
        stiffness_nm_rad=2e5 * stiffness_scale, damping_ratio=damping_ratio, meter_noise_nm=0.0
    )
    j, w0, h = 97.5, 120.0, quiet.period_s
    fit, _ = identify_offline(AxleBench.at_speed(quiet, axle, (j, j), w0), j / 2, SHAFT_MODEL)
    rig = AxleBench.at_speed(quiet, axle, (j, j), w0)
    shaft = fit.axle(SHAFT_MODEL)
    loop = AxleLoop(Vehicle(), TABLE2_ROADS["horizontal"], quiet, "d", w0, h, j, shaft)
    carried = []
    for k in range(600):
        brakes = (-1000.0, -1000.0 - (2 * STEP_NM if k >= 200 else 0.0))
        rig.sense(*brakes)
        left, right = rig.left, rig.right
        u = loop.step(
            left.measured_torque,
            right.measured_torque,
            left.measured_speed,
            right.measured_speed,
            rig.shaft.measured_torque_nm,
        )
        carried.append(rig.shaft.torque_nm)
        rig.step(*u, *brakes)
    final = float(np.mean(carried[-100:]))
    return max(float(np.max(carried[200:])) - final, 0.0) / STEP_NM


def equivalent_damping(overshoot: float) -> float:
    """ζ of the second-order step response with this overshoot: e^(−ζπ/√(1−ζ²)) = OS."""
    if overshoot <= 1e-3:
        return 1.0
    if overshoot >= 1.0:
        return 0.0
    log = math.log(overshoot)
    return -log / math.sqrt(math.pi**2 + log**2)


def damping() -> Figure:
    cases = {(k, z): step_overshoot(k, z) for k in STIFFNESS for z in DAMPING_RATIOS}
    worst = max(cases, key=lambda c: cases[c])
    return Figure(
        "shaft's closed-loop ζ from a step in T_d, worst",
        equivalent_damping(cases[worst]),
        "",
        0.5,
        better="higher",
        note=f"at k ×{worst[0]:g}, ζ {worst[1]:g}; overshoot per k ×/ζ: "
        + " ".join(f"{k:g}/{z:g}:{100 * o:.0f} %" for (k, z), o in cases.items())
        + "; one overshoot, no second swing: the shaft lags its reference on the step and the "
        "feedback's catch-up overshoots (docs/load-simulation.md)",
    )


def figures() -> Iterator[Figure]:
    yield from chamber_rms()
    yield from chamber_e()
    yield damping()
