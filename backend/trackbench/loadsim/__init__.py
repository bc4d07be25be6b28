"""Load simulation: the bench spindle made to behave like one drive wheel of the vehicle.

Pure and step-based: every per-period object (`BenchPlant`, `VehicleWheel`, the controllers,
`SideLoop`) takes and returns Python floats and allocates nothing in `step`, so the same objects
run offline and in the 1 kHz real-time loop. No I/O, no CAN, no web.

Sign convention (physics.md §4), kept everywhere in this package: every torque is signed on the
spindle, positive in the direction of rotation; the spindle turns one way, ω ≥ 0; a braking torque
is negative, friction M0 and the resistances R are negative while turning, the loading motor's
T_m has either sign. The spindle balance is J·dω/dt = T + M0 + T_m. The target (vehicle) side is
reflected to the spindle: inertias divided by i_r², ground forces times r/i_r.
docs/load-simulation.md gives each controller's diagram, transfer function and tuning rule.
"""

from trackbench.loadsim.controllers import VARIANTS, Controller, Variant, make_controller
from trackbench.loadsim.inertia import FlywheelChoice, mixed_inertia_torque, select_flywheels
from trackbench.loadsim.loop import SideLoop
from trackbench.loadsim.plant import Bench, BenchPlant, Friction, Motor, Sensors
from trackbench.loadsim.runner import LoadSimRun, RunConfig, simulate, summary
from trackbench.loadsim.scenarios import INPUTS, InputName
from trackbench.loadsim.target import VehicleWheel, WheelTarget
from trackbench.loadsim.tuning import Design, design

__all__ = [
    "INPUTS",
    "VARIANTS",
    "Bench",
    "BenchPlant",
    "Controller",
    "Design",
    "FlywheelChoice",
    "Friction",
    "InputName",
    "LoadSimRun",
    "Motor",
    "RunConfig",
    "Sensors",
    "SideLoop",
    "Variant",
    "VehicleWheel",
    "WheelTarget",
    "design",
    "make_controller",
    "mixed_inertia_torque",
    "select_flywheels",
    "simulate",
    "summary",
]
