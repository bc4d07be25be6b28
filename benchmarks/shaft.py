"""The transfer torque (issue 14): the hard axle's controller on its estimated shaft.

Dry runs of the paper's stops against the twin as built (its shaft k ×0.9, ζ ×1.2 of the
datasheet's) and against twins whose shaft is half or twice as stiff, over SEEDS noise seeds,
the loop on the shaft its first spin-up identified (what it found is in the notes):
the chamber torque against T_d in N·m at 1 and 2 MPa, its E at 3 MPa twice — against the
reference vehicle (the verdict's channel: the brakes' own truth is in it) and against the
emulated vehicle's own T_d (the controller's share). Then the shaft's closed-loop damping,
the least damped mode fitted from its torque's response to a step in T_d on the two-spindle
plant, shafts ×0.5…×2 and ζ 0.1…0.5, with each step's overshoot beside it.
"""

from __future__ import annotations

import itertools
import math
import statistics
from collections.abc import Iterator

from benchmarks.report import Figure
from trackbench.analysis.modes import least_damped
from trackbench.analysis.stop_result import StopResult
from trackbench.analysis.stops import analyse_run
from trackbench.bench.truth import TwinTruth
from trackbench.loadsim import Axle
from trackbench.loadsim.shaft_step import PERIOD_S, free_response, overshoot, shaft_step
from trackbench.worker.plan import paper_plan, select_stops
from trackbench.worker.run import dry_run
from trackbench.worker.settings import LoopSettings

SEEDS = 20  # issue 14: robustness over ≥ 20 seeds
STIFFNESS = (0.5, 1.0, 2.0)  # × the loop's model of the shaft
DAMPING_RATIOS = (0.1, 0.3, 0.5)  # issue 14: ζ 0.1–0.5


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


def damping() -> Figure:
    """The least damped closed-loop mode fitted from the shaft torque's free response after a
    step (analysis/modes, shaft_step.free_response), worst over the shafts; beside it each
    shaft's overshoot, which is the feed-forward's and the brakes' trend's."""
    cases = {}
    for k, z in itertools.product(STIFFNESS, DAMPING_RATIOS):
        response = shaft_step(Axle(stiffness_nm_rad=2e5 * k, damping_ratio=z, meter_noise_nm=0.0))
        mode = least_damped(free_response(response), PERIOD_S)
        cases[k, z] = (1.0 if mode is None else mode.damping_ratio, overshoot(response))
    worst = min(cases, key=lambda c: cases[c][0])
    return Figure(
        "shaft's closed-loop ζ from a step in T_d, worst",
        cases[worst][0],
        "",
        0.5,
        better="higher",
        note=f"the least damped mode of the free response after the step (matrix pencil, from"
        f" the trend's window on), at k ×{worst[0]:g},"
        f" ζ {worst[1]:g}; ζ and overshoot per k ×/ζ: "
        + " ".join(f"{k:g}/{z:g}:{d:.2f},{100 * o:.0f} %" for (k, z), (d, o) in cases.items())
        + "; the overshoot is the feed-forward's on a step faster than any brake, through the"
        " brakes' 41 ms trend (docs/load-simulation.md)",
    )


def figures() -> Iterator[Figure]:
    yield from chamber_rms()
    yield from chamber_e()
    yield damping()
