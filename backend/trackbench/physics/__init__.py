"""The vehicle and mu-split road model: pure functions and immutable parameters, SI units.

No I/O here: the worker, the twin, the offline tools and the tests all call the same code.
physics.md (../shared/design) is the reference; docs/model.md says where and why we depart from
the paper's printed formulas.
"""

from trackbench.physics import ground, integrals
from trackbench.physics.brakes import BrakeSystem, PressureLag
from trackbench.physics.parameters import TABLE2_ROADS, Road, Vehicle
from trackbench.physics.quasistatic import QuasiStatic, evaluate, evaluate_states
from trackbench.physics.simulation import (
    BrakingRun,
    ModelRangeError,
    PressureProfile,
    simulate_stop,
    speed_from_spindle_rpm,
)
from trackbench.physics.validation import ParameterError

__all__ = [
    "TABLE2_ROADS",
    "BrakeSystem",
    "BrakingRun",
    "ModelRangeError",
    "ParameterError",
    "PressureLag",
    "PressureProfile",
    "QuasiStatic",
    "Road",
    "Vehicle",
    "evaluate",
    "evaluate_states",
    "ground",
    "integrals",
    "simulate_stop",
    "speed_from_spindle_rpm",
]
